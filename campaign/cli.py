"""The ``campaign`` command line (typer). Thin: parse, call :mod:`campaign.api`, print.

Exit status: 0 success; 1 some jobs failed; 2 invalid config, store or usage (one line on
stderr, nothing written).
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, NoReturn

import typer

from campaign import api
from campaign.config import CampaignError

app = typer.Typer(
    name="campaign",
    help="Monte Carlo campaigns of vehicle-bridge interaction on solid slab bridges.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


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
) -> None:
    """Run the campaign's jobs that are not done yet; rerun to resume an interrupted launch.

    Exit status: 0 all jobs done, 1 some jobs failed (reasons on stderr and in the job table),
    2 invalid config or store (nothing written).
    """
    try:
        summary = api.launch(
            config, jobs=jobs, seeds=seeds, store=store, new_store=new_store, progress=not quiet
        )
    except CampaignError as exc:
        _fail(exc)
    typer.echo(str(summary))
    for job_id, reason in summary.failures:
        typer.echo(f"failed {job_id}: {reason}", err=True)
    raise typer.Exit(0 if summary.ok else 1)


@app.command()
def status(
    store: Annotated[Path, typer.Argument(help="Store directory (e.g. data/nine_scenarios).")],
) -> None:
    """Jobs planned, done, failed and remaining, per scenario."""
    try:
        st = api.open_store(store)
        table = st.status()
        meta = st.meta()
    except CampaignError as exc:
        _fail(exc)
    typer.echo(f"campaign '{meta['name']}' (config {meta['config_hash']}, {meta['seeds']} seeds)")
    typer.echo(table.to_string(index=False))
    totals = table[["planned", "done", "failed", "remaining"]].sum()
    typer.echo(", ".join(f"{k} {v}" for k, v in totals.items()))


if __name__ == "__main__":
    app()
