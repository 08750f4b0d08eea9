"""Ctrl-C during a launch: one line, exit status 130, a consistent store that a rerun finishes."""

import signal
import subprocess
import sys
import time

from storecheck import SMOKE

from campaign import api
from campaign.verify import verify_store


def test_sigint_stops_cleanly_and_rerun_finishes(tmp_path):
    store = tmp_path / "store"
    cmd = [sys.executable, "-m", "campaign.cli", "launch", str(SMOKE), "--seeds", "60",
           "--jobs", "1", "--store", str(store), "-q"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and len(list(store.glob("jobs/*.json"))) < 3:
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and "interrupted" in lines[0] and "Traceback" not in err
    assert verify_store(store).problems == []
    done = len(api.open_store(store).done_ids())
    assert 0 < done < 61
    rerun = api.launch(SMOKE, jobs=1, seeds=60, store=store, progress=False)
    assert rerun.ok and rerun.skipped == done and rerun.done == 61 - done
