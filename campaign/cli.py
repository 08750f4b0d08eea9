"""The ``campaign`` command line (typer). Thin: parse, call the stage that does the work, print.

Exit status: 0 success; 1 some jobs failed (``launch``) or the store is not consistent
(``verify``); 2 invalid config, store, backend or usage, another launch writing the store, or a
store that could not be written (one line on stderr; nothing written, or what was stored before
kept for a rerun); 3 an unexpected error (one line on stderr naming the command, the store and
the exception; the traceback in a log file, see :mod:`campaign.crash`).
"""

from __future__ import annotations

import json
import logging
from pathlib import Path
from typing import Annotated, NoReturn

import typer

from campaign.cli_options import TlsCaFile, TlsCert, TlsKey, tls_files
from campaign.config.checks import count_problem
from campaign.crash import GuardedTyper
from campaign.errors import CampaignError
from campaign.report.options import CODE_FACTOR, SMALL_SHARE, check_options
from campaign.version import __version__

app = GuardedTyper(
    name="campaign",
    help="Monte Carlo campaigns of vehicle-bridge interaction on solid slab bridges.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _version(value: bool) -> None:
    """Print the version and exit (``--version``)."""
    if value:
        typer.echo(f"campaign {__version__}")
        raise typer.Exit()


@app.callback()
def main(
    verbose: Annotated[int, typer.Option("--verbose", "-v", count=True,
                                         help="Show diagnostics on stderr (-v info, -vv debug).")
                       ] = 0,
    version: Annotated[bool, typer.Option("--version", callback=_version, is_eager=True,
                                          help="Print the version and exit.")] = False,
) -> None:
    """Monte Carlo campaigns of vehicle-bridge interaction on solid slab bridges."""
    level = {0: logging.WARNING, 1: logging.INFO}.get(verbose, logging.DEBUG)
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s", force=True)


def _fail(exc: Exception) -> NoReturn:
    """Report a campaign error in one line on stderr and exit with status 2."""
    typer.echo(f"error: {exc}", err=True)
    raise typer.Exit(2)


@app.command()
def launch(
    config: Annotated[Path, typer.Argument(help="Campaign YAML file (see configs/).")],
    jobs: Annotated[
        int, typer.Option("--jobs", "-j", help="Worker processes; 1 runs in this process.")
    ] = 2,
    seeds: Annotated[
        int | None,
        typer.Option(help="Random roads per grid cell instead of the config's 'seeds'."),
    ] = None,
    store: Annotated[
        Path | None,
        typer.Option(help="Store directory instead of the config's (default data/<name>)."),
    ] = None,
    new_store: Annotated[
        bool,
        typer.Option(
            "--new-store",
            help="If the store holds a different campaign, delete it and start a new one.",
        ),
    ] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar.")] = False,
    backend: Annotated[
        str | None,
        typer.Option(help="Where jobs run: 'local' (joblib processes) or 'dask' (a Dask "
                          "cluster; results are identical). Default: the config's backend."),
    ] = None,
    scheduler: Annotated[
        str | None,
        typer.Option(help="Dask scheduler address, e.g. tcp://host:8786 (implies --backend "
                          "dask); without it, dask starts a local cluster of --jobs workers."),
    ] = None,
    until_ci: Annotated[
        float | None,
        typer.Option("--until-ci", help="Add seeds in rounds, per scenario, until the "
                     "half-width of the 95 % confidence interval of the mean FDAF is at most "
                     "this (e.g. 0.005); the first round has the config's (or --seeds) seeds."),
    ] = None,
    max_seeds: Annotated[
        int | None,
        typer.Option("--max-seeds", help="With --until-ci: most seeds per scenario (default "
                                         "10 x the first round's)."),
    ] = None,
    until_moments: Annotated[
        str | None,
        typer.Option("--until-moments", help="With --until-ci: the moment types that must "
                     "reach it, comma-separated (default mx_sag; e.g. mx_sag,my_sag,mn_sag)."),
    ] = None,
    tls_ca_file: TlsCaFile = None,
    tls_cert: TlsCert = None,
    tls_key: TlsKey = None,
) -> None:
    """Run the campaign's jobs that are not done yet; rerun to resume an interrupted launch.

    One launch at a time writes a store: a second one on the same store is refused. With
    --until-ci, a rerun of the same command resumes the rounds.

    Exit status: 0 all jobs done, 1 some jobs failed (reasons on stderr and in the job table),
    2 invalid config, store or backend, store in use by another launch (nothing written), or a
    store that could not be written (the launch stops; rerun it to resume), 130 interrupted
    (Ctrl-C; rerun to resume).
    """
    from campaign.run.launch import launch as run_launch

    try:
        summary = run_launch(
            config, jobs=jobs, seeds=seeds, store=store, new_store=new_store,
            progress=not quiet, backend=backend, scheduler=scheduler, until_ci=until_ci,
            max_seeds=max_seeds, until_moments=until_moments,
            tls=tls_files(tls_ca_file, tls_cert, tls_key),
        )
    except CampaignError as exc:
        _fail(exc)
    except KeyboardInterrupt:
        typer.echo("interrupted: the finished jobs are stored; run the same command again to "
                   "finish the rest", err=True)
        raise typer.Exit(130) from None
    typer.echo(str(summary))
    if until_ci is not None:
        from campaign.run.until_ci import format_until
        from campaign.store.store import open_store

        typer.echo(format_until(open_store(summary.store).meta()["until_ci"]))
    for job_id, reason in summary.failures:
        typer.echo(f"failed {job_id}: {reason}", err=True)
    raise typer.Exit(0 if summary.ok else 1)


@app.command()
def status(
    store: Annotated[Path, typer.Argument(help="Store directory (e.g. data/nine_scenarios).")],
) -> None:
    """Jobs planned, done, failed and remaining per scenario; failures by reason, flagged jobs;
    per scenario the crossings done (seeds) and the half-width of the 95 % confidence interval
    of the mean FDAF (hw_<moment>: of mx_sag, or of the moments of the last --until-ci).

    A job is 'flagged' when it is done but qualified, e.g. a wheel lost contact with the road
    (solver.contact_loss: record). A damaged store (a job record unreadable, a done job's file
    missing or not of its recorded size, rows without a done record) is one line naming the
    file and the commands that fix it, exit status 2 (`campaign verify` looks deeper).
    """
    from campaign.stats.ci_precision import DEFAULT_MOMENTS, precision_table, with_precision
    from campaign.store.store import open_store

    try:
        st = open_store(store)
        st.assert_healthy()
        meta = st.meta()
        until = meta.get("until_ci")
        moments = tuple(until["moments"]) if until else DEFAULT_MOMENTS
        table = with_precision(st.status(), precision_table(st, moments))
        faults = st.fault_counts()
    except CampaignError as exc:
        _fail(exc)
    target = (f"; until-ci {until['width']:g} on {','.join(moments)}, at most "
              f"{until['max_seeds']} seeds" if until else "")
    typer.echo(f"campaign '{meta['name']}' (config {meta['config_hash']}, {meta['seeds']} seeds"
               f"{target})")
    for col in [c for c in table.columns if c == "seeds" or c.startswith("hw_")]:
        table[col] = [("" if v != v or v is None else f"{v:.4g}") for v in table[col].astype(float)]
    typer.echo(table.to_string(index=False))
    for what, counts in (("failed by reason", faults["failed"]),
                         ("flagged (done)", faults["flagged"])):
        if counts:
            typer.echo(f"{what}: " + ", ".join(f"{k} {v}" for k, v in counts.items()))
    totals = table[["planned", "done", "failed", "remaining"]].sum()
    typer.echo(", ".join(f"{k} {v}" for k, v in totals.items()))


@app.command()
def verify(
    store: Annotated[Path, typer.Argument(help="Store directory (e.g. data/nine_scenarios).")],
    repair: Annotated[bool, typer.Option(
        "--repair", help="Move damaged files (and all the rows of their jobs) into "
                         "<store>/quarantine/ and mark those jobs pending: the next launch "
                         "recomputes them, bit-identical.")] = False,
) -> None:
    """Check that a store is consistent: every done job's files readable, of their recorded size
    and hash, complete; no rows without a done job; statistics complete; list the problems.

    Leftovers of an interrupted launch or compaction that no reader counts (temporary files,
    jobs committed but not yet published) are notes, not problems: the next launch finishes
    them.

    Exit status: 0 consistent (after the repair, with --repair), 1 not consistent, 2 no such
    store, or (--repair) another launch writing it.
    """
    from campaign.store.repair import repair_store
    from campaign.store.verify import verify_store

    try:
        result = repair_store(store) if repair else verify_store(store)
    except CampaignError as exc:
        _fail(exc)
    typer.echo(str(result))
    after = result.after if repair else result
    raise typer.Exit(0 if after.ok else 1)


@app.command()
def compact(
    store: Annotated[Path, typer.Argument(help="Store directory (e.g. data/nine_scenarios).")],
) -> None:
    """Merge the finished jobs' files into one file per table, kind and scenario (row groups of
    at most 65536 rows); readers see the same rows before, during and after. A later launch
    still resumes and extends the store; compact again to merge its new files.

    Exit status: 0 done, 2 no such store, another launch writing it, or a damaged store
    (nothing merged from a damaged file: run `campaign verify --repair` first).
    """
    from campaign.store.compact import compact_store

    try:
        summary = compact_store(store)
    except CampaignError as exc:
        _fail(exc)
    typer.echo(str(summary))


@app.command()
def simulate(
    config: Annotated[Path | None, typer.Option(help="A campaign YAML: simulate one cell of it "
                                                     "(its bridge, vehicle, road and solver).")
                      ] = None,
    cell: Annotated[list[str] | None, typer.Option(help="With --config: KEY=VALUE of the cell "
                                                        "(path, speed, road_class, "
                                                        "damping_ratio or a swept key); "
                                                        "repeat for several.")] = None,
    path: Annotated[str, typer.Option(help="Study path 1, 2 or 3, or a vehicle-centreline "
                                           "offset from the bridge centreline (m).")] = "2",
    speed: Annotated[float, typer.Option(help="Vehicle speed (m/s).")] = 20.0,
    static: Annotated[bool, typer.Option("--static", help="Static analysis only.")] = False,
    seed: Annotated[int, typer.Option(help="Seed of the random road (numpy default_rng; with "
                                           "--config, the campaign's seed index).")] = 0,
    road_class: Annotated[str, typer.Option(help="ISO 8608 class A..H, or 'smooth'.")] = "A",
    solver: Annotated[str, typer.Option(help="'modal' (fast) or 'uncoupled' (the study's "
                                             "iteration on the full FE model).")] = "modal",
    dt: Annotated[float, typer.Option(help="Time step (s).")] = 0.002,
    tolerance: Annotated[float, typer.Option(help="Uncoupled iteration tolerance (fraction "
                                                  "of the max deflection).")] = 0.02,
    mesh: Annotated[int, typer.Option(help="Elements along each side of the deck.")] = 18,
    nu: Annotated[float, typer.Option(help="Poisson's ratio of the slab.")] = 0.2,
    out: Annotated[Path | None, typer.Option(help="Write the per-node envelopes (static and "
                                                  "total, kN m/m) to this Parquet file.")] = None,
    planes_out: Annotated[Path | None, typer.Option(help="Write the per-plane envelopes to "
                                                         "this Parquet file.")] = None,
) -> None:
    """One crossing: of the study's truck on the study's deck, or of one cell of any campaign
    config (--config FILE --cell KEY=VALUE): largest moments, DAF and FDAF, the time taken."""
    from campaign.tools import simulate as sim_mod

    try:
        for target in (out, planes_out):
            if target is not None and not target.parent.exists():
                raise CampaignError(f"--out: folder {target.parent} does not exist")
        if config is not None:
            job = sim_mod.config_job(config, sim_mod.parse_cells(cell or []), seed, static)
            title = sim_mod.job_title(job)
            sim = sim_mod.simulate_job(job)
        else:
            if cell:
                raise CampaignError("--cell: needs --config FILE")
            offset, cfg = sim_mod.simulation_config(path, speed, mesh, road_class, solver, dt,
                                                    tolerance, nu)
            title = f"path offset {offset:g} m, " + (
                "static" if static else
                f"{speed:g} m/s, road class {road_class}, seed {seed}, solver {solver}")
            sim = sim_mod.simulate(offset, None if static else speed, seed, cfg.bridge_params(),
                                   cfg.truck_params(), cfg.road_params(), cfg.solver_params())
    except CampaignError as exc:
        _fail(exc)
    typer.echo(title)
    typer.echo(sim_mod.format_summary(sim))
    nodes, planes = sim_mod.envelope_frames(sim)
    for frame, target in ((nodes, out), (planes, planes_out)):
        if target is not None:
            frame.to_parquet(target, index=False)
            typer.echo(f"wrote {target}")


@app.command()
def bench(
    repeat: Annotated[int, typer.Option(help="Timed runs of each case (after a warm-up).")] = 5,
    reference: Annotated[bool, typer.Option(help="Also time the study's uncoupled solver and "
                                                 "check the fast solver against it.")] = True,
    growth: Annotated[bool, typer.Option(help="Also time crossings versus mesh size and "
                                              "speed.")] = False,
    forms: Annotated[bool, typer.Option(help="Also time crossings of the bridge forms "
                                             "(skew, three continuous spans).")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON instead of a table.")] = False,
) -> None:
    """Time the engine: set-up, static case, plate and beam crossings, both solvers."""
    from campaign.tools.bench import format_bench, run_bench

    problem = count_problem("--repeat", repeat)
    if problem:
        _fail(CampaignError(problem))
    result = run_bench(repeat=repeat, reference=reference, growth=growth, forms=forms)
    typer.echo(json.dumps(result, indent=2) if as_json else format_bench(result))


@app.command()
def vehicles(
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON instead of a table.")] = False,
    config: Annotated[Path | None, typer.Option(
        help="List this campaign file's vehicles with the natural frequencies and the energy "
             "split of each mode instead of the library.")] = None,
) -> None:
    """The vehicle library: name, axles, gross mass (kg), DOFs, first frequency, source."""
    from campaign.physics.vehicles.library import format_library, library_json

    if config is None:
        typer.echo(library_json() if as_json else format_library())
        return
    from campaign.tools.vehicle_modes import config_vehicles_rows, config_vehicles_text

    try:
        text = (json.dumps(config_vehicles_rows(config), indent=2) if as_json
                else config_vehicles_text(config))
    except CampaignError as exc:
        _fail(exc)
    typer.echo(text)


@app.command()
def report(
    store: Annotated[Path, typer.Argument(help="Store directory (e.g. data/nine_scenarios).")],
    out: Annotated[
        Path | None,
        typer.Option(help="Output directory for report.html, summary.csv, findings.csv and "
                          "the PNGs (default <store>/report)."),
    ] = None,
    code_factor: Annotated[
        float, typer.Option(help="Code dynamic amplification factor the FDAF is compared with "
                                 "(1.26 for the study's deck).")
    ] = CODE_FACTOR,
    design_quantile: Annotated[
        float | None,
        typer.Option(help="Design moments as this quantile over the seeds (e.g. 0.95) instead "
                          "of their envelope over all seeds."),
    ] = None,
    small_share: Annotated[
        float, typer.Option(help="A moment whose static magnitude is below this share of its "
                                 "family's largest is reported as a dynamic increment (kN m/m), "
                                 "not as a ratio, and not compared with the code factor.")
    ] = SMALL_SHARE,
    backend: Annotated[
        str | None,
        typer.Option(help="Where the statistics run: 'local' (this process) or 'dask' (one "
                          "task per scenario; the workers read the store and write each "
                          "scenario's tables under stats/, so it must be on a file system they "
                          "share). Results are identical."),
    ] = None,
    scheduler: Annotated[
        str | None,
        typer.Option(help="Dask scheduler address, e.g. tcp://host:8786 (implies --backend "
                          "dask); without it, dask starts a local cluster of --jobs workers."),
    ] = None,
    jobs: Annotated[
        int, typer.Option("--jobs", "-j", help="Local processes for the statistics (one "
                                               "scenario each at a time) and the figures; 1 "
                                               "runs in this process. Results are identical.")
    ] = 2,
    assessment: Annotated[
        bool, typer.Option("--assessment/--no-assessment", help="The Assessment section (when "
                                                                "the config has an assessment "
                                                                "block).")
    ] = True,
    scenario: Annotated[
        list[str] | None,
        typer.Option(help="KEY=VALUE (repeatable): also draw the maps, orientation curves and "
                          "probability plots of the scenarios with these key values (a sweep "
                          "draws them for its governing scenarios only)."),
    ] = None,
    tls_ca_file: TlsCaFile = None,
    tls_cert: TlsCert = None,
    tls_key: TlsKey = None,
) -> None:
    """Statistics (recomputed if jobs were added), findings, figures and an HTML report.

    Writes report.html (self-contained: findings, figures by question, methods, reproducibility,
    full tables), summary.csv, findings.csv and the PNGs; prints the findings.
    """
    problem = count_problem("--jobs", jobs)
    if problem:
        _fail(CampaignError(problem))
    try:
        check_options(code_factor, design_quantile, small_share)
    except CampaignError as exc:
        _fail(exc)
    from campaign.stats.layer_process import cancel_prefetched, prefetch_layers

    prefetch_layers(store)  # the assessment's capacities, beside the imports below
    from campaign.processes import stop_processes
    from campaign.report.html import run_report
    from campaign.stats.backends import stats_on

    try:
        if backend is not None or scheduler is not None:
            stats_on(store, backend, scheduler, jobs, tls_files(tls_ca_file, tls_cert, tls_key),
                     design_quantile=design_quantile)
        text = run_report(store, out_dir=out, code_factor=code_factor,
                          design_quantile=design_quantile, small_share=small_share, jobs=jobs,
                          assessment=assessment, scenarios=scenario or ())
    except CampaignError as exc:
        _fail(exc)
    finally:
        cancel_prefetched()
        stop_processes()
    typer.echo(text)


@app.command()
def sensitivity(
    seeds: Annotated[int, typer.Option(help="Random roads per variant (same seeds for all).")] = 10,
    speed: Annotated[float, typer.Option(help="Speed of the crossings (m/s).")] = 20.0,
) -> None:
    """How f1, the static maxima and the FDAF move with the parameters the study leaves open."""
    from campaign.tools.sensitivity import sensitivity_table

    problem = count_problem("--seeds", seeds) or (None if speed > 0 else
                                                  f"--speed: must be > 0 (got {speed!r})")
    if problem:
        _fail(CampaignError(problem))
    typer.echo(sensitivity_table(seeds=seeds, speed=speed).to_string(
        index=False, float_format=lambda v: f"{v:.4g}"))


if __name__ == "__main__":
    app()
