"""Faults: SIGKILL at many points of a launch and of the statistics step, and numerical faults.

Kill and resume: a launch (or the statistics computation) runs in a subprocess that SIGKILLs
itself at a chosen point: inside a job, in the middle of writing a data file's bytes, before a
temporary file's fsync, before or after a chosen rename (``os.replace`` is wrapped). After each
kill, ``campaign verify`` must find the store consistent, the Parquet datasets as pandas reads
them must hold only rows of done jobs, and a relaunch (or recomputation) must give exactly the
content of an uninterrupted run: a job's result is a pure function of its parameters and seed.

Numerical faults are injected by wrapping the engine (NaN, inf, divergence) or are real: the
study's uncoupled iteration with max_iterations = 1 cannot converge, and a class H road at 25 m/s
lifts wheels off the road (tests/test_interaction.py shows that case on its own).
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from storecheck import KEYS, group_alive, read_table
from typer.testing import CliRunner

from campaign import api
from campaign import engine as real_engine
from campaign.cli import app
from campaign.config.loading import validate_config
from campaign.engine import Envelopes
from campaign.physics.solvers.interaction import SolverError
from campaign.stats import stats_tables as tables_module
from campaign.stats.scenario_jobs import scenario_jobs
from campaign.stats.stats_tables import StatsTables, compute_stats, process_mapper, stats_current
from campaign.store.verify import verify_store

SMOKE = Path(__file__).resolve().parents[1] / "configs" / "smoke.yaml"
SEEDS = 3  # 1 static + 3 crossings

# Runs a launch or the statistics of a store, SIGKILLing itself at the n-th hit of a point.
HARNESS = r"""
import os, signal, sys
import campaign.engine as engine
import campaign.store.writing as writing

mode, point, nth, when, *args = sys.argv[1:]
nth, hits = int(nth), [0]

def hit():
    hits[0] += 1
    return hits[0] == nth

def die():
    os.kill(os.getpid(), signal.SIGKILL)

if point.startswith("replace:"):
    pattern, real_replace = point.split(":", 1)[1], os.replace
    def replace(src, dst, *a, **k):
        match = pattern in os.fspath(dst)
        if match and when == "before" and hit():
            die()
        real_replace(src, dst, *a, **k)
        if match and when == "after" and hit():
            die()
    os.replace = replace
elif point == "fsync":
    real_fsync = os.fsync
    def fsync(fd):
        if os.path.isfile(f"/proc/self/fd/{fd}") and hit():
            die()
        real_fsync(fd)
    os.fsync = fsync
elif point == "mid-write":  # half of a data file's bytes in its temporary file
    from campaign.store.atomic import atomic_write
    real_bytes = writing.atomic_write_bytes
    def write_bytes(dest, data, tmp_dir=None):
        if dest.suffix == ".parquet" and hit():
            def torn(fh):
                fh.write(data[: len(data) // 2])
                fh.flush()
                die()
            atomic_write(dest, torn, tmp_dir)
        real_bytes(dest, data, tmp_dir)
    writing.atomic_write_bytes = write_bytes
elif point == "added":  # the n-th scenario's tables added to the sink: kill the process group
    import campaign.stats.folder as sink
    real_add = sink.TableSink.add
    def add(self, parts):
        scenario = "factors" in parts
        real_add(self, parts)
        if scenario and hit():
            os.killpg(0, signal.SIGKILL)  # this process and its statistics workers
    sink.TableSink.add = add
elif point == "crossing":
    # The launch's writer thread stores each job while the next crossing runs: before dying
    # inside the nth crossing, wait (on the files) until the jobs before it are stored (the
    # static and nth - 1 crossings: records and both tables published, nothing staged).
    import glob, time
    store = args[args.index("--store") + 1]
    def stored(n):
        count = lambda pattern: len(glob.glob(os.path.join(store, pattern)))
        tmp = os.path.join(store, ".tmp")
        return (count("jobs/*.json") == n and count("envelopes/kind=*/*.parquet") == n
                and count("planes/kind=*/*.parquet") == n
                and not (os.path.isdir(tmp) and os.listdir(tmp)))
    real_crossing = engine.crossing_envelopes
    def crossing(*a, **k):
        if hit():
            deadline = time.monotonic() + 120.0
            while not stored(nth) and time.monotonic() < deadline:
                time.sleep(0.01)
            die()
        return real_crossing(*a, **k)
    engine.crossing_envelopes = crossing

if mode == "launch":
    from campaign.cli import app
    app(["launch", *args], prog_name="campaign")
elif mode == "stats-processes":
    from campaign.stats.stats_tables import compute_stats, process_mapper
    compute_stats(args[0], mapper=process_mapper(2))
else:
    from campaign.stats.stats_tables import compute_stats
    compute_stats(args[0])
"""

# (point, n-th hit, before/after): with --jobs 1 a launch writes campaign.json and jobs.parquet,
# then per job (static first, then crossings by seed) its envelopes and planes (temporary file,
# fsync, rename to the staged name in .tmp), its record (temporary file, fsync, rename into
# jobs/), publishes both files, and rewrites jobs.parquet (every job while the table is small).
# So the 7th file fsync is the 2nd job's envelopes, the 3rd rename into .tmp is the 2nd job's
# envelopes, the 2nd rename into jobs/ is the 2nd job's commit.
LAUNCH_KILLS = {
    "writing campaign.json": ("replace:campaign.json", 1, "before"),
    "inside the 2nd crossing": ("crossing", 2, "before"),
    "mid-write of a data file": ("mid-write", 3, "before"),
    "temporary file written, before fsync": ("fsync", 7, "before"),
    "jobs.parquet being rewritten after a job": ("replace:jobs.parquet", 2, "before"),
    "file whole, before its rename to staged": ("replace:/.tmp/", 3, "before"),
    "both files staged, before the commit": ("replace:/jobs/", 2, "before"),
    "committed, nothing published": ("replace:/jobs/", 2, "after"),
    "envelopes published, planes not": ("replace:/planes/", 2, "before"),
    "after the last job, before tidying": ("replace:/planes/", SEEDS + 1, "after"),
}
STATS_KILLS = {
    "stats: before the first table": ("replace:/stats/", 1, "before"),
    "stats: half of the tables": ("replace:/stats/", 3, "after"),
    "stats: all tables, before the manifest": ("replace:manifest.json", 1, "before"),
}
# The state each statistics kill point is named after: (manifest there, tables the killed
# computation published, tables still in its temporary files, its spool there). The tables are
# renamed into place in their order, then the manifest is written; it was removed first.
_TABLES = [n for n in StatsTables.__dataclass_fields__ if n != "key"]
STATS_STATES = {
    "stats: before the first table": (False, [], _TABLES, True),
    "stats: half of the tables": (False, _TABLES[:3], _TABLES[3:], True),
    "stats: all tables, before the manifest": (False, _TABLES, [], True),
}


# The state each launch kill point is named after, before anything resumes: campaign.json
# written, job records committed (all 'done'), data files published per table, and what the
# staging folder .tmp holds ("tmp:<file>" a temporary file being written, "staged:<table>" a
# whole data file waiting for its job's commit).
LAUNCH_STATES = {
    "writing campaign.json": (False, 0, 0, 0, ["tmp:campaign.json"]),
    "inside the 2nd crossing": (True, 2, 2, 2, []),
    "mid-write of a data file": (True, 1, 1, 1, ["tmp:envelopes"]),
    "temporary file written, before fsync": (True, 1, 1, 1, ["tmp:envelopes"]),
    "jobs.parquet being rewritten after a job": (True, 1, 1, 1, ["tmp:jobs.parquet"]),
    "file whole, before its rename to staged": (True, 1, 1, 1, ["tmp:envelopes"]),
    "both files staged, before the commit": (True, 1, 1, 1, ["staged:envelopes",
                                                             "staged:planes", "tmp:record"]),
    "committed, nothing published": (True, 2, 1, 1, ["staged:envelopes", "staged:planes"]),
    "envelopes published, planes not": (True, 2, 2, 1, ["staged:planes"]),
    "after the last job, before tidying": (True, SEEDS + 1, SEEDS + 1, SEEDS + 1, []),
}


def _staging(name: str) -> str:
    """What an entry of .tmp is: a temporary file ('.<target>.<pid>.<random>.tmp') or a staged
    data file ('<job id>.<table>.parquet')."""
    if name.startswith(".") and name.endswith(".tmp"):
        target = name[1:].rsplit(".", 3)[0]
        if target in ("campaign.json", "jobs.parquet"):
            return f"tmp:{target}"
        kind = target.split(".", 1)[1]
        return "tmp:record" if kind == "json" else f"tmp:{kind.removesuffix('.parquet')}"
    return f"staged:{name.split('.')[1]}"


def _launch_state(store: Path) -> tuple:
    """(campaign.json there, job records, envelopes files, planes files, .tmp entries)."""
    records = [json.loads(p.read_text()) for p in sorted(store.glob("jobs/*.json"))]
    assert all(r["status"] == "done" for r in records)
    tmp = store / ".tmp"
    staging = sorted(_staging(p.name) for p in tmp.iterdir()) if tmp.is_dir() else []
    return ((store / "campaign.json").exists(), len(records),
            len(list(store.glob("envelopes/kind=*/*.parquet"))),
            len(list(store.glob("planes/kind=*/*.parquet"))), staging)


def _launch_args(store: Path) -> list[str]:
    return [str(SMOKE), "--store", str(store), "--seeds", str(SEEDS), "--jobs", "1", "--quiet"]


def _killed(mode: str, kill: tuple[str, int, str], args: list[str]) -> None:
    """Run the harness; it must have died of SIGKILL (so the point was reached)."""
    point, nth, when = kill
    proc = subprocess.run([sys.executable, "-c", HARNESS, mode, point, str(nth), when, *args],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == -9, f"not killed at {kill}: {proc.returncode} {proc.stderr[-500:]}"




def _files(store: Path) -> list[str]:
    """Relative paths of the results (data files and job records)."""
    return sorted(p.relative_to(store).as_posix() for p in store.rglob("*")
                  if p.is_file() and p.suffix in (".parquet", ".json")
                  and p.parts[len(store.parts)] in ("envelopes", "planes", "jobs"))


def _assert_same_content(store: Path, reference: Path) -> None:
    """Same files, same rows, bit-identical values, same job statuses."""
    assert _files(store) == _files(reference)
    for table in KEYS:
        got = read_table(store, table)
        assert not got.duplicated(KEYS[table]).any()
        pd.testing.assert_frame_equal(got, read_table(reference, table), check_exact=True)
    status = {r["job_id"]: r["status"] for r in api.open_store(store).records()}
    assert status == {r["job_id"]: r["status"] for r in api.open_store(reference).records()}
    assert not (store / ".tmp").exists()


def _assert_readers_see_only_committed_jobs(store: Path) -> None:
    """What pandas reads of the datasets (every file readable) is of committed jobs only, each
    with all its rows; a job counts as done once both its tables are published."""
    if not (store / "campaign.json").exists():
        return
    st = api.open_store(store)
    committed = {r["job_id"]: r for r in st.records() if r["status"] == "done"}
    assert st.done_ids() <= set(committed)
    for table in KEYS:
        if any((store / table).glob("kind=*/*.parquet")):
            rows = pd.read_parquet(store / table).groupby("job_id").size()
            assert set(rows.index) <= set(committed)
            assert all(rows[j] == committed[j][f"rows_{table}"] for j in rows.index)


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    """An uninterrupted launch, with its statistics."""
    ref = tmp_path_factory.mktemp("reference") / "store"
    api.launch(SMOKE, jobs=1, seeds=SEEDS, store=ref, progress=False)
    compute_stats(ref)
    return ref


@pytest.fixture(scope="module")
def fewer(tmp_path_factory) -> Path:
    """A launch of one seed fewer, with its statistics: stale statistics for the reference."""
    store = tmp_path_factory.mktemp("fewer") / "store"
    api.launch(SMOKE, jobs=1, seeds=SEEDS - 1, store=store, progress=False)
    compute_stats(store)
    return store


@pytest.mark.parametrize("name", list(LAUNCH_KILLS))
@pytest.mark.slow
def test_launch_killed_then_verified_and_resumed_to_the_same_content(tmp_path, reference, name):
    store = tmp_path / "store"
    _killed("launch", LAUNCH_KILLS[name], _launch_args(store))
    assert _launch_state(store) == LAUNCH_STATES[name]
    report = verify_store(store)
    assert report.ok, str(report)
    _assert_readers_see_only_committed_jobs(store)
    if (store / "campaign.json").exists():  # an interrupted launch is no damage
        assert CliRunner().invoke(app, ["status", str(store)]).exit_code == 0
    summary = api.launch(SMOKE, jobs=1, seeds=SEEDS, store=store, progress=False)
    assert summary.ok and summary.skipped + summary.done == SEEDS + 1
    _assert_same_content(store, reference)
    assert verify_store(store).ok


@pytest.mark.slow
def test_a_kill_between_commit_and_publish_is_pending_not_done(tmp_path):
    store = tmp_path / "store"
    _killed("launch", LAUNCH_KILLS["committed, nothing published"], _launch_args(store))
    result = CliRunner().invoke(app, ["verify", str(store)])
    assert result.exit_code == 0, result.output
    assert "1 pending" in result.stdout and "not yet published" in result.stdout
    st = api.open_store(store)
    assert len(st.records()) == 2 and len(st.done_ids()) == 1  # committed, but not a result yet
    assert st.status()["done"].sum() == 1


def _inodes(store: Path) -> dict[str, int]:
    """Inode of each published stats table (a rename into place gives a new one)."""
    return {p.stem: p.stat().st_ino for p in (store / "stats").glob("*.parquet")}


def _stats_state(store: Path, before: dict[str, int]) -> tuple:
    """(manifest there, tables published since ``before`` in table order, tables in temporary
    files in table order, a spool there) of a killed statistics computation."""
    folder = store / "stats"
    now = _inodes(store)
    temps = {p.name.split(".")[1] for p in folder.glob(".*.parquet.*.tmp")}
    return ((folder / "manifest.json").exists(),
            [n for n in _TABLES if n in now and now[n] != before.get(n)],
            [n for n in _TABLES if n in temps], any(folder.glob(".spool.*")))


def _stats_tables(store: Path) -> dict[str, pd.DataFrame]:
    names = [n for n in StatsTables.__dataclass_fields__ if n != "key"]
    return {n: pd.read_parquet(store / "stats" / f"{n}.parquet") for n in names}


@pytest.mark.parametrize("stale", [False, True], ids=["fresh", "over-stale-stats"])
@pytest.mark.parametrize("name", list(STATS_KILLS))
@pytest.mark.slow
def test_statistics_killed_then_verified_and_recomputed_to_the_same_tables(
    tmp_path, reference, fewer, name, stale
):
    store = tmp_path / "store"  # the reference's results, without its statistics
    shutil.copytree(reference, store, ignore=shutil.ignore_patterns("stats"))
    if stale:  # statistics of fewer jobs exist (the campaign has grown since)
        shutil.copytree(fewer / "stats", store / "stats")
        assert not stats_current(store)
    before = _inodes(store)
    _killed("stats", STATS_KILLS[name], [str(store)])
    assert _stats_state(store, before) == STATS_STATES[name]
    report = verify_store(store)
    assert report.ok, str(report)
    assert "stats/" in " ".join(report.notes)  # the interrupted computation is noticed
    compute_stats(store)
    assert verify_store(store).ok
    got, want = _stats_tables(store), _stats_tables(reference)
    for n in want:
        pd.testing.assert_frame_equal(got[n], want[n], check_exact=True)
    assert json.loads((store / "stats" / "manifest.json").read_text())["key"] == json.loads(
        (reference / "stats" / "manifest.json").read_text())["key"]


@pytest.mark.slow
def test_statistics_on_two_processes_killed_after_the_scenario(tmp_path, reference):
    # `campaign report --jobs 2` killed (with its workers) once the scenario's tables were
    # added: no table is published, the spool is a noted leftover, and the next computation
    # gives the reference's tables. The store's one scenario is reduced in two parts, one per
    # process, and finished in the killed process (the last scenarios `_plan` splits).
    store = tmp_path / "store"
    shutil.copytree(reference, store, ignore=shutil.ignore_patterns("stats"))
    plan = tables_module._plan(scenario_jobs(api.open_store(store).jobs()), 2)
    assert [whole for _, _, whole in plan] == [False, False]
    proc = subprocess.Popen([sys.executable, "-c", HARNESS, "stats-processes", "added", "1",
                             "after", str(store)], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == -9, err[-500:]
    deadline = time.monotonic() + 60
    while group_alive(proc.pid) and time.monotonic() < deadline:  # the workers are gone too
        time.sleep(0.05)
    assert not group_alive(proc.pid)
    left = [p for p in (store / "stats").iterdir() if p.name.startswith(".")]
    assert any(p.name.startswith(".spool.") for p in left)
    assert any(p.name.startswith(".factors.parquet.") and p.stat().st_size > 0 for p in left)
    assert not (store / "stats" / "manifest.json").exists()
    report = verify_store(store)
    assert report.ok and "temporary file(s) in stats/" in " ".join(report.notes)
    compute_stats(store, mapper=process_mapper(2))
    got, want = _stats_tables(store), _stats_tables(reference)
    for n in want:
        pd.testing.assert_frame_equal(got[n], want[n], check_exact=True)
    # the killed computation's temporary tables and spool are gone with the next one
    assert [p.name for p in (store / "stats").iterdir() if p.name.startswith(".")] == [".lock"]
    report = verify_store(store)
    assert report.ok and stats_current(store)
    assert "temporary file(s) in stats/" not in " ".join(report.notes)


def test_verify_finds_real_damage(tmp_path, reference):
    # The checks must be able to fail: a torn data file, an orphan, a record without its files.
    store = tmp_path / "store"
    api.launch(SMOKE, jobs=1, seeds=SEEDS, store=store, progress=False)
    compute_stats(store)
    assert verify_store(store).ok
    st = api.open_store(store)
    records = sorted(st.records(), key=lambda r: r["job_id"])
    torn = st.data_path("planes", records[0]["kind"], records[0]["job_id"])
    torn.write_bytes(torn.read_bytes()[:200])
    orphan = st.data_path("envelopes", "total", "0123456789abcdef")
    orphan.write_bytes(st.data_path("envelopes", records[1]["kind"],
                                    records[1]["job_id"]).read_bytes())
    st.data_path("envelopes", records[2]["kind"], records[2]["job_id"]).unlink()
    (store / "stats" / "design.parquet").write_bytes(b"PAR1")
    result = CliRunner().invoke(app, ["verify", str(store)])
    assert result.exit_code == 1
    problems = [line for line in result.stdout.splitlines() if line.startswith("problem: ")]
    text = "\n".join(problems)
    assert len(problems) == 4, result.stdout
    assert "unreadable" in text and "orphan" in text and "file is missing" in text
    assert "stats/design.parquet" in text


# --- numerical faults ------------------------------------------------------------------------


def _smoke(**changes) -> dict:
    data = yaml.safe_load(SMOKE.read_text())
    for block, values in changes.items():
        data[block] = {**data.get(block, {}), **values} if isinstance(values, dict) else values
    return data


def _poisoned(value: float, call: int):
    """crossing_envelopes whose ``call``-th result holds ``value`` at one node."""
    crossing = real_engine.crossing_envelopes
    calls = [0]

    def poisoned(model, path_offset, speed, road, rng):
        env, info = crossing(model, path_offset, speed, road, rng)
        calls[0] += 1
        if calls[0] != call:
            return env, info
        mx_max, mx_min = env.extremes["mx"]
        bad = mx_max.copy()
        bad[3] = value
        extremes = {**env.extremes, "mx": (bad, mx_min)}
        return Envelopes(env.node_x, env.node_y, extremes, env.theta_deg, env.mn_max,
                         env.mn_min, env.mnt_max, env.mnt_min), info

    return poisoned


def _status_lines(store: Path) -> list[str]:
    result = CliRunner().invoke(app, ["status", str(store)])
    assert result.exit_code == 0, result.output
    return result.stdout.splitlines()


@pytest.mark.parametrize("value,fault", [(np.nan, "non-finite"), (np.inf, "non-finite")])
def test_nan_or_inf_response_is_failed_with_its_reason_and_never_stored(
    tmp_path, monkeypatch, value, fault
):
    cfg = validate_config(_smoke(seeds=3))
    # --jobs 1 runs the crossings in seed order: the 2nd call is seed 1.
    monkeypatch.setattr(real_engine, "crossing_envelopes", _poisoned(value, call=2))
    store = tmp_path / "s"
    summary = api.launch(cfg, jobs=1, store=store, progress=False)
    assert (summary.done, summary.failed) == (3, 1)
    st = api.open_store(store)
    failed = [r for r in st.records() if r["status"] == "failed"]
    assert [(r["seed"], r["fault"]) for r in failed] == [(1, fault)]
    assert "NaN or inf" in failed[0]["reason"]
    assert 1 not in set(st.envelopes(filters=[("kind", "==", "total")])["seed"])
    assert np.isfinite(st.envelopes()["mx_max"]).all()
    assert f"failed by reason: {fault} 1" in _status_lines(store)
    assert verify_store(store).ok


def test_divergence_is_failed_with_its_reason(tmp_path, monkeypatch):
    def diverging(*args, **kwargs):
        raise SolverError("non-finite modal response: the integration diverged")

    monkeypatch.setattr(real_engine, "crossing_envelopes", diverging)
    store = tmp_path / "s"
    result = CliRunner().invoke(app, ["launch", str(SMOKE), "--store", str(store), "-q",
                                      "-j", "1"])
    assert result.exit_code == 1 and "SolverError: non-finite" in result.stderr
    assert "failed by reason: diverged 2" in _status_lines(store)
    assert set(api.open_store(store).envelopes()["kind"].astype(str)) == {"static"}


@pytest.mark.slow
def test_non_converging_iteration_is_failed_and_excluded(tmp_path):
    # The study's uncoupled iteration needs at least two iterations to compare deflections, so
    # max_iterations = 1 can never meet the tolerance: every step hits the cap.
    cfg = validate_config(_smoke(solver={"method": "uncoupled", "max_iterations": 1,
                                         "tolerance": 1e-9}, seeds=1))
    store = tmp_path / "s"
    summary = api.launch(cfg, jobs=1, store=store, progress=False)
    assert (summary.done, summary.failed) == (1, 1)  # the static job needs no iteration
    (rec,) = [r for r in api.open_store(store).records() if r["status"] == "failed"]
    assert rec["fault"] == "not converged" and rec["reason"].startswith("did not converge")
    assert rec["converged"] is False and rec["max_iterations_used"] == 1
    assert "failed by reason: not converged 1" in _status_lines(store)
    assert set(api.open_store(store).envelopes()["kind"].astype(str)) == {"static"}
    # With the study's settings the same crossing converges and is kept.
    ok = validate_config(_smoke(solver={"method": "uncoupled"}, seeds=1))
    assert api.launch(ok, jobs=1, store=tmp_path / "ok", progress=False).failed == 0


@pytest.mark.parametrize("mode", ["record", "error"])
def test_contact_loss_is_flagged_or_failed_and_counted(tmp_path, mode):
    # Class H (4^7 x class A spectral density) at 25 m/s: tyre forces go negative.
    cfg = validate_config(_smoke(road={"road_class": "H"}, solver={"contact_loss": mode},
                                 grid={"paths": {"2": 0.0}, "speeds": [25.0]}, seeds=2))
    store = tmp_path / "s"
    summary = api.launch(cfg, jobs=1, store=store, progress=False)
    st = api.open_store(store)
    totals = [r for r in st.records() if r["kind"] == "total"]
    lines = _status_lines(store)
    if mode == "record":
        assert all(r["contact_loss"] and r["min_tyre_force"] < 0 for r in totals)
        assert summary.failed == 0
        assert all(r["flags"] == ["contact loss"] for r in totals)
        assert "flagged (done): contact loss 2" in lines
        assert st.status().set_index("kind").loc["total", "flagged"] == 2
    else:
        assert summary.failed == 2 and all(r["fault"] == "contact loss" for r in totals)
        assert all("minimum tyre force -" in r["reason"] for r in totals)
        assert "failed by reason: contact loss 2" in lines
        assert st.envelopes(filters=[("kind", "==", "total")]).empty
