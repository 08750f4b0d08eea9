"""The local worker processes of the statistics and the figures (campaign/processes.py): stopped
when a command is done with them, and started again by the next call; and what the command line
and the report's own process import. Each test runs in a fresh interpreter, so no worker of another
test is about."""

from __future__ import annotations

import ast
import subprocess
import sys
import textwrap

import pytest

SCRIPT = textwrap.dedent("""
    import os
    import psutil
    from campaign.processes import in_processes, stop_processes

    first = set(in_processes(2, lambda _: os.getpid(), range(8)))
    assert first and os.getpid() not in first, first  # worker processes ran the tasks
    assert first <= {p.pid for p in psutil.Process().children(recursive=True)}
    workers = [psutil.Process(p) for p in first]
    stop_processes()
    # killed: wait for each to end (a killed process may still be a zombie for a moment)
    _, alive = psutil.wait_procs(workers, timeout=120)
    assert not alive, alive
    squares = list(in_processes(2, lambda x: (x * x, os.getpid()), range(5)))
    assert [q for q, _ in squares] == [0, 1, 4, 9, 16], squares
    assert not {pid for _, pid in squares} & first  # the next call started new workers
    stop_processes()
    stop_processes()  # no workers: nothing to do
    print("ok")
""")


def _printed(code: str) -> str:
    """What ``code`` prints in a fresh interpreter (which must exit 0)."""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    return out.stdout.strip()


@pytest.mark.slow
def test_workers_are_stopped_and_started_again():
    assert _printed(SCRIPT) == "ok"


def _imported(modules: str, names: tuple[str, ...]) -> list[str]:
    """Which of ``names`` are imported after importing ``modules`` in a fresh interpreter."""
    return ast.literal_eval(_printed(f"import sys, {modules}; "
                         f"print([m for m in {names!r} if m in sys.modules])"))


def test_the_command_line_imports_no_analysis_code():
    # The command line imports a stage when a command needs it: `campaign --help` and a bad
    # option answer without the 2.5-3 s of imports of the analysis and the report.
    heavy = ("pandas", "scipy", "matplotlib", "pyarrow", "numba", "campaign.report.html",
             "campaign.run.launch")
    assert _imported("campaign.cli", heavy) == []


@pytest.mark.slow
def test_the_report_process_imports_no_scipy():
    # The report's own process reads the fitted tables; only the workers fit and draw
    # (scipy.stats is about 1 s of imports on this machine's cores).
    assert _imported("campaign.report.html, campaign.stats.stats_tables", ("scipy",)) == []


def test_importing_campaign_sets_arrows_allocator_options_and_keeps_the_users():
    # mimalloc reads its options when pyarrow loads: campaign sets them first (and the worker
    # processes inherit them); a value already in the environment is kept
    import os
    import subprocess
    import sys

    from campaign.allocator import MIMALLOC_ENV

    probe = ("import campaign, os, sys; import pyarrow; "
             "print(os.environ['MIMALLOC_PURGE_DELAY'], os.environ['MIMALLOC_ARENA_EAGER_COMMIT'])")
    env = {k: v for k, v in os.environ.items() if k not in MIMALLOC_ENV}
    out = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == [MIMALLOC_ENV["MIMALLOC_PURGE_DELAY"],
                   MIMALLOC_ENV["MIMALLOC_ARENA_EAGER_COMMIT"]]
    env["MIMALLOC_PURGE_DELAY"] = "25"
    out = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True,
                         check=True).stdout.split()
    assert out[0] == "25"
