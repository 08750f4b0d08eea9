"""Launching campaigns end to end with the real engine on small configs.

Two runs of the same config are compared exactly: a job's result is a pure function of its
parameters and seed (fixed ARPACK start vector, one BLAS thread per job), identical across runs,
processes and --jobs values.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from storecheck import KEYS, assert_same_store, group_alive, read_table
from threadpoolctl import threadpool_limits
from typer.testing import CliRunner

from campaign import api
from campaign import engine as real_engine
from campaign.cli import app
from campaign.physics.params import PlateParams, SolverParams, TruckParams

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
SMOKE = CONFIGS / "smoke.yaml"






def test_launch_resume_and_query(tmp_path):
    store = tmp_path / "smoke"
    first = api.launch(SMOKE, jobs=1, store=store, progress=False)
    assert (first.planned, first.skipped, first.done, first.failed) == (3, 0, 3, 0)
    before = read_table(store, "envelopes")
    again = api.launch(SMOKE, jobs=1, store=store, progress=False)
    assert (again.planned, again.skipped, again.done) == (3, 3, 0)
    pd.testing.assert_frame_equal(read_table(store, "envelopes"), before)
    # The query of the README, as written: one path, static and total rows, 6 x 6 mesh.
    df = pd.read_parquet(f"{store}/envelopes", filters=[("path", "==", "2")])
    assert len(df) == 3 * 7 * 7 and set(df["path"]) == {"2"}
    assert sorted(df.groupby("seed").size().index) == [-1, 0, 1]
    total = df[df["kind"] == "total"].sort_values(["seed", "x", "y"])
    assert total["speed"].eq(20.0).all()
    # Two seeds, two roads: their envelopes differ.
    by_seed = [g["mx_max"].to_numpy() for _, g in total.groupby("seed")]
    assert not np.allclose(by_seed[0], by_seed[1], rtol=1e-6)


@pytest.mark.slow
def test_jobs_1_and_jobs_2_give_the_same_store(tmp_path):
    one = api.launch(SMOKE, jobs=1, seeds=4, store=tmp_path / "one", progress=False)
    two = api.launch(SMOKE, jobs=2, seeds=4, store=tmp_path / "two", progress=False)
    assert one.done == two.done == 5
    assert_same_store(tmp_path / "one", tmp_path / "two")


def test_more_seeds_extend_the_store_and_status_counts(tmp_path):
    store = tmp_path / "s"
    api.launch(SMOKE, jobs=1, seeds=1, store=store, progress=False)
    result = CliRunner().invoke(app, ["status", str(store)])
    assert result.exit_code == 0
    lines = result.stdout.splitlines()
    assert "remaining" in lines[1] and lines[-1] == "planned 3, done 2, failed 0, remaining 1"
    grown = api.launch(SMOKE, jobs=1, seeds=3, store=store, progress=False)
    assert (grown.skipped, grown.done) == (2, 2)
    assert api.open_store(store).status()["remaining"].sum() == 0


def test_status_of_a_missing_store_is_a_one_line_error(tmp_path):
    result = CliRunner().invoke(app, ["status", str(tmp_path / "nowhere")])
    assert result.exit_code == 2 and len(result.stderr.strip().splitlines()) == 1
    assert "not a campaign store" in result.stderr and not (tmp_path / "nowhere").exists()


@pytest.mark.slow
def test_static_rows_match_the_engine_for_the_study_path_2(tmp_path):
    summary = api.launch(CONFIGS / "nine_scenarios.yaml", jobs=2, seeds=1,
                         store=tmp_path / "nine", progress=False)
    assert (summary.planned, summary.done) == (3 + 9, 12)
    stored = pd.read_parquet(tmp_path / "nine" / "envelopes",
                             filters=[("kind", "==", "static"), ("path", "==", "2")])
    with threadpool_limits(limits=1):  # as the jobs run: bit-identical
        expected = real_engine.static_envelopes(
            real_engine.build_model(PlateParams(), TruckParams(), SolverParams()), 0.0
        ).nodes_frame()
    stored = stored.sort_values(["x", "y"], ignore_index=True)
    expected = expected.sort_values(["x", "y"], ignore_index=True)
    assert len(stored) == 19 * 19
    pd.testing.assert_frame_equal(stored[list(expected.columns)], expected, check_exact=True)
    planes = pd.read_parquet(tmp_path / "nine" / "planes", filters=[("kind", "==", "total")])
    assert len(planes) == 9 * 19 * 19 * 180 and planes["theta"].between(0, 179).all()


def test_changed_config_is_refused_unless_new_store(tmp_path):
    store = tmp_path / "s"
    api.launch(SMOKE, jobs=1, seeds=1, store=store, progress=False)
    changed = tmp_path / "changed.yaml"
    changed.write_text(SMOKE.read_text().replace("approach: 20.0", "approach: 25.0"))
    before = sorted(p.name for p in (store / "jobs").iterdir())
    result = CliRunner().invoke(app, ["launch", str(changed), "--store", str(store), "-q"])
    assert result.exit_code == 2
    assert len(result.stderr.strip().splitlines()) == 1 and "--new-store" in result.stderr
    assert sorted(p.name for p in (store / "jobs").iterdir()) == before
    result = CliRunner().invoke(app, ["launch", str(changed), "--store", str(store), "-q",
                                      "--seeds", "1", "--new-store"])
    assert result.exit_code == 0, result.output
    # The static job does not depend on the road, so only the crossing is a new job.
    after = {r["job_id"]: r["kind"] for r in api.open_store(store).records()}
    assert sorted(after.values()) == ["static", "total"]
    assert [f"{j}.json" for j, k in after.items() if k == "total"][0] not in before


def test_a_failing_job_sets_exit_status_1_and_is_retried(tmp_path, monkeypatch):
    calls = []
    crossing = real_engine.crossing_envelopes

    def fails_first(*args, **kwargs):
        calls.append(1)
        if len(calls) == 1:
            raise FloatingPointError("diverged")
        return crossing(*args, **kwargs)

    monkeypatch.setattr(real_engine, "crossing_envelopes", fails_first)
    store = tmp_path / "s"
    result = CliRunner().invoke(app, ["launch", str(SMOKE), "--store", str(store), "-j", "1", "-q"])
    assert result.exit_code == 1
    assert "1 failed" in result.stdout and "FloatingPointError: diverged" in result.stderr
    jobs = api.open_store(store).jobs()
    assert jobs["status"].value_counts().to_dict() == {"done": 2, "failed": 1}
    monkeypatch.setattr(real_engine, "crossing_envelopes", crossing)
    result = CliRunner().invoke(app, ["launch", str(SMOKE), "--store", str(store), "-j", "1", "-q"])
    assert result.exit_code == 0 and "2 already done, 1 done now" in result.stdout
    assert not read_table(store, "envelopes").duplicated(KEYS["envelopes"]).any()


def _launch_cmd(store: Path, seeds: int) -> list[str]:
    return [sys.executable, "-m", "campaign.cli", "launch", str(SMOKE), "--store", str(store),
            "--seeds", str(seeds), "--jobs", "2", "--quiet"]


@pytest.mark.slow
def test_killed_launch_resumes_to_the_same_store(tmp_path):
    seeds = 24
    killed, reference = tmp_path / "killed", tmp_path / "reference"
    proc = subprocess.Popen(_launch_cmd(killed, seeds), start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if len(list((killed / "jobs").glob("*.json"))) >= 2:
            break
        time.sleep(0.005)
    assert proc.poll() is None, "the launch ended before it could be killed: raise `seeds`"
    os.killpg(proc.pid, signal.SIGKILL)  # the launcher and its workers
    proc.wait(timeout=30)
    for _ in range(200):
        if not group_alive(proc.pid):
            break
        time.sleep(0.05)
    assert not group_alive(proc.pid)
    n_done = len(list((killed / "jobs").glob("*.json")))
    assert 2 <= n_done < seeds + 1  # really interrupted
    rerun = subprocess.run(_launch_cmd(killed, seeds), capture_output=True, text=True, timeout=300)
    assert rerun.returncode == 0, rerun.stderr
    assert f"{n_done} already done" in rerun.stdout
    full = subprocess.run(_launch_cmd(reference, seeds), capture_output=True, text=True,
                          timeout=300)
    assert full.returncode == 0, full.stderr
    assert_same_store(killed, reference)
    assert not (killed / ".tmp").exists()
    assert np.isfinite(read_table(killed, "planes")["mn_max"]).all()


@pytest.mark.parametrize("jobs", [1, 2])
def test_the_jobs_files_are_encoded_where_the_jobs_run(tmp_path, monkeypatch, jobs):
    # The writing process stores the bytes the workers encoded (JobResult.encoded): every
    # done job reaches Store.write_done with its files encoded and no frames to encode.
    from campaign.store.store import Store

    real_write, seen = Store.write_done, []

    def write_done(self, record, keys=None, frames=None, *, encoded=None):
        seen.append((keys, frames, None if encoded is None else sorted(encoded)))
        return real_write(self, record, keys, frames, encoded=encoded)

    monkeypatch.setattr(Store, "write_done", write_done)
    summary = api.launch(SMOKE, jobs=jobs, seeds=2, store=tmp_path / "s", progress=False)
    assert summary.done == len(seen) > 0
    assert all(keys is None and frames is None and parts == ["envelopes", "planes"]
               for keys, frames, parts in seen)


@pytest.mark.slow
def test_windows_of_jobs_give_the_same_store(tmp_path, monkeypatch):
    # The local backend hands the workers WINDOW_JOBS jobs at a time: windows of two jobs (five
    # jobs, three windows) store what one process does.
    from campaign.run import local

    monkeypatch.setattr(local, "WINDOW_JOBS", 2)
    one = api.launch(SMOKE, jobs=1, seeds=4, store=tmp_path / "one", progress=False)
    two = api.launch(SMOKE, jobs=2, seeds=4, store=tmp_path / "two", progress=False)
    assert one.done == two.done == 5
    assert_same_store(tmp_path / "one", tmp_path / "two")


def test_an_encoded_result_travels_without_its_values(tmp_path, monkeypatch):
    # A worker's result, once its files are encoded, carries the node coordinates only: what
    # waits in the writing process is the encoded bytes, not the planes' arrays.
    import pickle

    from campaign.run import launch as launch_module

    real_record, seen = launch_module.job_record, []

    def job_record(result, config_hash):
        seen.append((result.envelopes.mn_max.size, result.envelopes.extremes,
                     len(pickle.dumps(result.envelopes)), result.encoded is not None))
        return real_record(result, config_hash)

    monkeypatch.setattr(launch_module, "job_record", job_record)
    api.launch(SMOKE, jobs=2, seeds=2, store=tmp_path / "s", progress=False)
    assert len(seen) == 3  # the static job and two crossings
    assert all(size == 0 and extremes == {} and nbytes < 2_000 and encoded
               for size, extremes, nbytes, encoded in seen)
    assert {r["n_nodes"] for r in api.open_store(tmp_path / "s").records()} == {49}
