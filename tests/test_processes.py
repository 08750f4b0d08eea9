"""The local worker processes of the statistics and the figures (campaign/processes.py): started
ahead of the work, reused by the work, stopped when a command is done with them. Each test runs
in a fresh interpreter, so no worker of another test is about."""

from __future__ import annotations

import subprocess
import sys
import textwrap

SCRIPT = textwrap.dedent("""
    import os
    import psutil
    from campaign.processes import in_processes, start_processes, stop_processes, wait_started

    start_processes(2, ["json", "campaign.columns"])
    wait_started()  # the background start is over: its workers are up
    started = {p.pid for p in psutil.Process().children(recursive=True)}
    used = set(in_processes(2, lambda _: os.getpid(), range(8)))
    assert used and used <= started, (used, started)  # no second start
    stop_processes()
    assert not any(psutil.pid_exists(p) for p in used), used  # killed, and reaped
    again = list(in_processes(2, lambda x: x * x, range(5)))
    assert again == [0, 1, 4, 9, 16], again  # the next call starts new workers
    stop_processes()
    print("ok")
""")


def test_started_workers_are_reused_and_stopped():
    out = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "ok"


def test_the_command_line_imports_no_analysis_code():
    # `campaign report` starts its workers before it imports the report's code (about 2.5 s
    # of imports on this machine's cores), so importing the command line must not pull them in.
    code = ("import sys, campaign.cli; heavy = [m for m in ('pandas', 'scipy', 'matplotlib', "
            "'pyarrow', 'numba', 'campaign.report.html', 'campaign.run.launch') "
            "if m in sys.modules]; print(heavy)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "[]"


def test_the_report_process_imports_no_scipy():
    # The report's own process reads the fitted tables; only the workers fit and draw
    # (scipy.stats is about 1 s of imports on this machine's cores).
    code = ("import sys, campaign.report.html, campaign.analysis.tables; "
            "print([m for m in ('scipy',) if m in sys.modules])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "[]"
