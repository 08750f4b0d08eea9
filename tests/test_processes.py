"""The local worker processes of the statistics and the figures (campaign/processes.py): reused
from call to call, stopped when a command is done with them; and what the command line and the
report's own process import. Each test runs in a fresh interpreter, so no worker of another
test is about."""

from __future__ import annotations

import ast
import subprocess
import sys
import textwrap

SCRIPT = textwrap.dedent("""
    import os
    import psutil
    from campaign.processes import in_processes, stop_processes

    first = set(in_processes(2, lambda _: os.getpid(), range(8)))
    again = set(in_processes(2, lambda _: os.getpid(), range(8)))
    assert first and again <= first, (first, again)  # the second call reuses the workers
    assert first <= {p.pid for p in psutil.Process().children(recursive=True)}
    stop_processes()
    assert not any(psutil.pid_exists(p) for p in first), first  # killed, and reaped
    squares = list(in_processes(2, lambda x: x * x, range(5)))
    assert squares == [0, 1, 4, 9, 16], squares  # the next call starts new workers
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


def test_workers_are_reused_and_stopped():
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


def test_the_report_process_imports_no_scipy():
    # The report's own process reads the fitted tables; only the workers fit and draw
    # (scipy.stats is about 1 s of imports on this machine's cores).
    assert _imported("campaign.report.html, campaign.analysis.tables", ("scipy",)) == []
