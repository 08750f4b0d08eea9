"""The body of ``campaign report <store>``: findings, figures, methods, reproducibility and full
tables in one self-contained HTML file, with the PNGs and CSVs beside it.

Everything is built from the public tables of :mod:`campaign.analysis` (the ``stats/`` tables of
the store, recomputed when jobs were added), the store's static envelopes and its
``campaign.json``. Figures are drawn with matplotlib's object API on the Agg canvas (no pyplot,
no global backend change). Each output file is written whole or not at all. Moments in kN m/m,
x and y in m, theta in degrees, speed in m/s.
"""

from __future__ import annotations

import os
import shlex
from collections.abc import Sequence
from dataclasses import replace
from datetime import datetime, timezone
from pathlib import Path

import pandas as pd

from campaign.errors import ReportError
from campaign.processes import give_back
from campaign.report import page, parameters, sections
from campaign.report.assessment_report import assessment_section
from campaign.report.deck_outline import scenario_deck
from campaign.report.extreme_figures import EXTREMES_CSV, extremes_table
from campaign.report.findings import findings_sentences, findings_table, format_findings
from campaign.report.groups import FigureContext, ReportFigure, figure_groups
from campaign.report.lean_note import lean_sentence
from campaign.report.methods import axle_positions
from campaign.report.options import CODE_FACTOR, SMALL_SHARE, check_options
from campaign.report.pier_findings import PIER_CSV, pier_findings, pier_sentence
from campaign.report.render import render_all
from campaign.report.sections import RANK_CSV
from campaign.report.small import increments, static_shares
from campaign.report.summary_table import fault_line, scenario_columns, summary_table
from campaign.report.trend import restrict, sweep_view
from campaign.stats.stats_tables import StatsTables, load_stats, process_mapper
from campaign.store.atomic import atomic_write_bytes
from campaign.store.layout import STATS_DIR
from campaign.store.lean import LEAN
from campaign.store.lock import hold_lock
from campaign.store.store import Store, StoreSnapshot, open_store
from campaign.version import code_version


def _open(store_path: str | os.PathLike[str]) -> Store:
    """The store as of now (its job records read once for the whole report), or a one-line
    :class:`ReportError`."""
    root = Path(store_path)
    if not root.is_dir():
        raise ReportError(f"{root}: no such store directory")
    return StoreSnapshot(open_store(root).root)


def report_command(store_path: str | os.PathLike[str], out_dir: object, code_factor: float,
                   design_quantile: float | None, small_share: float,
                   scenarios: Sequence[str] = ()) -> str:
    """The ``campaign report`` command line equivalent to these arguments."""
    words = ["campaign", "report", str(store_path)]
    if out_dir is not None:
        words += ["--out", str(out_dir)]
    if code_factor != CODE_FACTOR:
        words += ["--code-factor", f"{code_factor:g}"]
    if design_quantile is not None:
        words += ["--design-quantile", f"{design_quantile:g}"]
    if small_share != SMALL_SHARE:
        words += ["--small-share", f"{small_share:g}"]
    for text in scenarios:
        words += ["--scenario", text]
    return shlex.join(words)


def _context(st: Store, stats: StatsTables, opts: dict) -> FigureContext:
    """What the figures are drawn from."""
    shares = static_shares(stats.factors, opts["small_share"])
    keys = scenario_columns(stats.factors)
    n_seeds = int(stats.factors.groupby(keys, dropna=False, observed=True)["seed"].nunique()
                  .max())
    offsets = st.meta().get("config", {}).get("grid", {}).get("paths", {})
    return FigureContext(st, stats, shares, increments(stats.summary, shares),
                         opts["code_factor"], opts["small_share"], opts["design_quantile"],
                         n_seeds, {str(k): float(v) for k, v in offsets.items()},
                         opts["drawn"], opts["correlations"])


def _random_tables(st: Store, stats: StatsTables) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The factors with the drawn random values, and their rank correlations."""
    jobs = st.jobs()
    drawn = parameters.drawn_factors(stats.factors, jobs)
    return drawn, parameters.rank_correlations(drawn, parameters.random_keys(jobs))


def _jobs_line(st: Store, stats: StatsTables, faults: str) -> str:
    """Finished and planned jobs, and faults."""
    planned = len(st.meta().get("planned", []))
    return (f"{len(st.done_ids())} of {planned} planned jobs done, "
            f"{stats.factors['job_id'].nunique()} crossings in the statistics; {faults}")


def _html(st: Store, stats: StatsTables, figs: list, tables: dict, opts: dict) -> str:
    """The report page."""
    meta = st.meta()
    summary, findings = tables["summary"], tables["findings"]
    seeds = (int(summary["n"].min()), int(summary["n"].max()), int(meta.get("seeds", 0)))
    made = datetime.now(timezone.utc).isoformat(timespec="seconds")
    parts = [
        ("findings", "Findings", "".join(page.paragraph(t) for t in tables["sentences"])
         + tables["trend"] + sections.findings_section(
             tables.get("shown", findings), [], opts["code_factor"])),
        *([("assessment", "Assessment", opts["assessment"])] if opts.get("assessment") else []),
        ("figures", "Figures", sections.figures_section(figs)),
        ("methods", "Methods and assumptions", sections.methods_section(
            meta.get("config", {}), seeds, axle_positions(meta.get("config", {})), summary,
            opts)),
        ("reproducibility", "Reproducibility", sections.repro_section(
            meta, code_version(), opts["command"], made, _jobs_line(st, stats, opts["faults"]))),
        ("tables", "Full tables", sections.tables_section(
            summary, stats.critical, stats.design_critical, opts["correlations"],
            tables["extremes"])),
    ]
    lead = (f"{stats.factors['job_id'].nunique():,} crossings over "
            f"{len(summary.drop_duplicates(scenario_columns(summary)))} scenarios; code factor "
            f"{opts['code_factor']:g}; moments in kN m/m.")
    return page.page(f"Campaign '{meta.get('name')}'", lead, parts)


def _write_figures(out: Path, ctx: FigureContext, jobs: int,
                   extra: Sequence[ReportFigure] = ()) -> tuple[list, dict[str, bytes]]:
    """Draw and write every PNG (on ``jobs`` processes), with the ``extra`` figures of other
    sections; the groups as (question, [(name, caption, png)]), and every PNG by name."""
    groups = figure_groups(ctx)
    figures = [f for g in groups for f in g.figures] + list(extra)
    pngs = {}
    for f, png in zip(figures, render_all((f.draw for f in figures), jobs), strict=True):
        atomic_write_bytes(out / f.name, png)
        pngs[f.name] = png
    return ([(g.question, [(f.name, f.caption, pngs[f.name]) for f in g.figures])
             for g in groups], pngs)


def _csv(frame: pd.DataFrame) -> bytes:
    """A frame as CSV bytes."""
    return frame.to_csv(index=False).encode("utf-8")


REPORT_LOCK = ".lock"
"""The lock a report holds in its store's ``report/`` folder: one report of a store at a time."""


def run_report(
    store_path: str | os.PathLike[str],
    out_dir: str | os.PathLike[str] | None = None,
    code_factor: float = CODE_FACTOR,
    design_quantile: float | None = None,
    small_share: float = SMALL_SHARE,
    jobs: int = 1,
    assessment: bool = True,
    scenarios: Sequence[str] = (),
) -> str:
    """Make the report of a store: statistics (recomputed if stale), tables, PNGs and HTML.

    Parameters
    ----------
    store_path : path
        Store directory.
    out_dir : path, optional
        Where ``report.html``, ``summary.csv``, ``findings.csv`` and the PNGs go (default
        ``<store>/report``).
    code_factor : float
        Code dynamic factor the FDAF is compared with (-), > 0.
    design_quantile : float, optional
        Design moments as this quantile over the seeds (e.g. 0.95) instead of their envelope.
    small_share : float
        Small-number threshold (-), in (0, 1): see :mod:`campaign.report.small`.
    jobs : int
        Processes that compute the statistics (if stale) and draw the figures; 1: this one.
    assessment : bool
        Add the "Assessment" section when the config has an ``assessment`` block.
    scenarios : sequence of str
        ``KEY=VALUE`` options: per-scenario figures also for the scenarios matching them all
        (a sweep draws them for its governing scenarios only, :mod:`campaign.report.trend`).

    Returns
    -------
    str
        The findings as text and where the files are.

    Raises
    ------
    ReportError, StoreError
        One-line messages: no store, no finished crossing with its static job, bad option,
        another report running on the store (it holds ``<store>/report/.lock`` for its whole
        run).
    """
    check_options(code_factor, design_quantile, small_share)
    st = _open(store_path)
    busy = f"{st.root}: another campaign report is running on this store; wait for it to finish"
    with hold_lock(st.root / "report" / REPORT_LOCK, busy=busy):
        return _write_report(st, store_path, out_dir, code_factor, design_quantile, small_share,
                             jobs, assessment, scenarios)


def _write_report(st: Store, store_path: str | os.PathLike[str],
                  out_dir: str | os.PathLike[str] | None, code_factor: float,
                  design_quantile: float | None, small_share: float, jobs: int,
                  assessment: bool, scenarios: Sequence[str]) -> str:
    """The report of ``st`` (see :func:`run_report`), its lock held."""
    stats = load_stats(st, process_mapper(jobs), plane_envelope=True,
                       design_quantile=design_quantile)
    if stats.factors.empty:
        why = ("; the config sets static: false, and the FDAF is a ratio to the static "
               "moments: launch a config with static: true"
               if st.meta().get("config", {}).get("static") is False else "")
        raise ReportError(f"{st.root}: no finished crossing with its static job to report "
                          f"on{why}")
    out = Path(out_dir) if out_dir is not None else st.root / "report"
    out.mkdir(parents=True, exist_ok=True)
    opts = {"code_factor": code_factor, "design_quantile": design_quantile,
            "small_share": small_share,
            "command": report_command(store_path, out_dir, code_factor, design_quantile,
                                      small_share, scenarios)
            + ("" if assessment else " --no-assessment"),
            "faults": fault_line(st)}  # reads every job record: once
    opts["drawn"], opts["correlations"] = _random_tables(st, stats)
    summary = summary_table(stats, code_factor, small_share)
    findings = findings_table(stats.design, summary)
    config_bridge = st.meta().get("config", {}).get("bridge", {})
    piers = pier_findings(stats.design, stats.node_summary,
                          lambda scen: scenario_deck(config_bridge, scen))
    tables = {"summary": summary, "findings": findings, "extremes": extremes_table(stats),
              "sentences": findings_sentences(findings, summary, code_factor, small_share)
              + [s for s in (pier_sentence(piers),) if s]}
    if st.planes_mode() == LEAN:  # say what a lean store cannot give
        tables["sentences"].append(lean_sentence())
    chosen, first, tables["trend"] = sweep_view(findings, scenarios, code_factor)
    tables["sentences"] = first + tables["sentences"]  # a sweep's trend first
    if chosen is not None:  # the table of the chosen scenarios (all of them in findings.csv)
        tables["shown"] = restrict(findings, chosen)
    atomic_write_bytes(out / "summary.csv", _csv(summary))
    atomic_write_bytes(out / "findings.csv", _csv(findings))
    if not piers.empty:
        atomic_write_bytes(out / PIER_CSV, _csv(piers))
    if not opts["correlations"].empty:
        atomic_write_bytes(out / RANK_CSV, _csv(opts["correlations"]))
    if not tables["extremes"].empty:
        atomic_write_bytes(out / EXTREMES_CSV, _csv(tables["extremes"]))
    from campaign.config.assessment_block import parse_assessment  # the config's models: on use

    block = parse_assessment(st.meta().get("config", {}).get("assessment"))
    section = assessment_section(st.root / STATS_DIR, block) \
        if assessment and block is not None else None
    ctx = replace(_context(st, stats, opts), findings=findings, chosen=chosen)
    give_back()  # what the statistics and tables freed, before the figures (the peak)
    figs, pngs = _write_figures(out, ctx, jobs, section.figures if section else ())
    if section is not None:
        opts["assessment"] = section.html(pngs)
    atomic_write_bytes(out / "report.html", _html(st, stats, figs, tables, opts).encode("utf-8"))
    n_figs = len(pngs)
    return (f"{format_findings(findings)}\n\n" + "\n".join(tables["sentences"]) +
            f"\n{opts['faults']}\n\nwrote {out / 'report.html'}, summary.csv, findings.csv, "
            + (f"{EXTREMES_CSV}, " if not tables["extremes"].empty else "")
            + (f"{PIER_CSV}, " if not piers.empty else "") + "and "
            f"{n_figs} figures (PNG) to {out}")
