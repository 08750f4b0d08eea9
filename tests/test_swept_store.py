"""Stores of swept and random campaigns: one column per swept key in the data files, own static
files of crossings with a random vehicle (checksummed, verified, repaired, compacted), DAF and
FDAF against a job's own static, statistics grouped by every swept key, and the report's
swept-key and random-parameter figures and rank-correlation table.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import duckdb
import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
from storecheck import SMOKE, assert_same_store
from typer.testing import CliRunner

from campaign import api
from campaign import engine as real_engine
from campaign.cli import app
from campaign.columns import STATIC, STATIC_ID, SWEPT, TOTAL, own_static_part
from campaign.config.loading import load_config, validate_config
from campaign.run.plan import expand_jobs, make_plan
from campaign.run.record import store_meta
from campaign.stats import scenario_stream
from campaign.stats.scenario_jobs import ScenarioJobs, scenario_jobs
from campaign.stats.stats_tables import compute_stats, table_names
from campaign.store.compact import compact_store
from campaign.store.layout import SCHEMAS, table_schema
from campaign.store.verify import verify_store

SPAN = {"name": "span", "bridge": {"type": "plate", "element_size": 1.5},
        "road": {"approach": 20.0}, "seeds": 1, "root_seed": 3,
        "grid": {"paths": {"2": 0.0}, "speeds": [20.0], "bridge.length": [6.0, 9.0],
                 "road.patch_length": [0.24, 0.3]}}
"""Two spans x two tyre patches, one seed: 2 static jobs and 4 crossings."""
MINI = {"name": "mini_span", "bridge": {"type": "plate", "element_size": 1.0},
        "road": {"approach": 20.0}, "seeds": 2, "root_seed": 1,
        "grid": {"paths": {"2": 0.0}, "speeds": [20.0], "bridge.length": [6.0, 9.0],
                 "vehicle.type": ["truck", "truck_forces"]},
        "random": {"vehicle.tractor_mass": {"dist": "normal", "mean": 4500.0, "cov": 0.1}}}
"""The issue's mini_span campaign (a shorter approach): 8 crossings with their own statics."""


def _cli(args: list) -> object:
    return CliRunner().invoke(app, [str(a) for a in args])


def _launch(config: dict, store: Path) -> None:
    summary = api.launch(config, store=store, jobs=1, progress=False)
    assert not summary.failures


@pytest.fixture(scope="module")
def span_store(tmp_path_factory) -> Path:
    store = tmp_path_factory.mktemp("span") / "store"
    _launch(SPAN, store)
    return store


@pytest.fixture(scope="module")
def mini_store(tmp_path_factory) -> Path:
    store = tmp_path_factory.mktemp("mini") / "store"
    _launch(MINI, store)
    return store


def test_envelopes_and_planes_rows_carry_every_swept_key(span_store):
    meta = json.loads((span_store / "campaign.json").read_text())
    assert meta[SWEPT] == {"bridge.length": "float64", "road.patch_length": "float64"}
    for table in ("envelopes", "planes"):
        rows = pd.read_parquet(span_store / table)
        assert {"bridge.length", "road.patch_length"} <= set(rows.columns)
        kind = rows["kind"].astype(str)
        static, total = rows[kind == STATIC], rows[kind == TOTAL]
        assert sorted(static["bridge.length"].unique()) == [6.0, 9.0]
        assert static["road.patch_length"].isna().all()  # a road key: null for a static job
        assert set(total.groupby(["bridge.length", "road.patch_length"]).groups) == {
            (6.0, 0.24), (6.0, 0.3), (9.0, 0.24), (9.0, 0.3)}
        # a span's rows lie on that span's deck
        assert (rows.groupby("bridge.length")["x"].max() <= [6.0, 9.0]).all()
    got = duckdb.sql(f"""SELECT "bridge.length" AS span, count(DISTINCT job_id) AS jobs
                         FROM read_parquet('{span_store}/envelopes/*/*.parquet',
                                           hive_partitioning = true)
                         WHERE kind = 'total' GROUP BY span ORDER BY span""").fetchall()
    assert got == [(6.0, 2), (9.0, 2)]
    assert verify_store(span_store).ok


def test_statistics_group_by_every_swept_key(span_store):
    stats = compute_stats(span_store, write=False, n_boot=50)
    for name in ("factors", "summary", "node_summary", "design", "extremes"):
        table = getattr(stats, name)
        assert {"bridge.length", "road.patch_length"} <= set(table.columns), name
    s = stats.summary
    one = s[(s["moment"] == "mx_sag") & s["theta"].isna() & (s["quantity"] == "fdaf")]
    assert len(one) == 4 and sorted(one["bridge.length"]) == [6.0, 6.0, 9.0, 9.0]
    assert set(one.groupby("bridge.length").size()) == {2}
    # each crossing is compared with the static of its own span (its record's static_id)
    jobs = api.open_store(span_store).jobs()
    statics = jobs[jobs["kind"] == STATIC].set_index("job_id")
    f = stats.factors[(stats.factors["moment"] == "mx_sag") & stats.factors["theta"].isna()]
    for _, row in f.iterrows():
        sid = jobs.set_index("job_id").loc[row["job_id"], STATIC_ID]
        assert statics.loc[sid, "scenario"]["bridge.length"] == row["bridge.length"]
    spans = f.groupby("bridge.length")["static_max"].unique()
    assert len(spans[6.0]) == 1 and len(spans[9.0]) == 1 and spans[9.0][0] > spans[6.0][0]


def test_own_static_files_are_stored_checksummed_and_verified(mini_store):
    st = api.open_store(mini_store)
    totals = [r for r in st.records() if r["kind"] == TOTAL]
    assert len(totals) == 8 and not [r for r in st.records() if r["kind"] == STATIC]
    for rec in totals:
        assert rec["own_static"] and rec[STATIC_ID] == rec["job_id"]
        for table in ("envelopes", "planes"):
            path = mini_store / table / f"kind={STATIC}" / f"{rec['job_id']}.parquet"
            assert path.is_file()
            digest = rec["files"][own_static_part(table)]
            assert digest["size"] == path.stat().st_size
            assert pq.read_table(path).num_rows == rec[f"rows_{own_static_part(table)}"]
    assert verify_store(mini_store).ok


@pytest.mark.slow
def test_fdaf_of_an_own_static_job_is_against_its_own_static(mini_store):
    stats = compute_stats(mini_store, write=False, n_boot=50)
    cfg = validate_config(MINI)
    job = next(j for j in expand_jobs(cfg) if j.kind == TOTAL and j.seed == 1
               and dict(j.sweeps)["vehicle.type"] == "truck")
    r = job.resolved()
    model = real_engine.build_model(r.bridge, job.resolved_vehicle(), r.solver)
    static = real_engine.static_envelopes(model, job.path_offset).nodes_frame()
    st = api.open_store(mini_store)
    stored = st.read_job_tables("envelopes", [job.job_id], kind=STATIC)[job.job_id].to_pandas()
    merged = stored.merge(static, on=["x", "y"], suffixes=("", "_own"))
    assert len(merged) == len(static) and np.array_equal(merged["mx_max"], merged["mx_max_own"])
    total = st.read_job_tables("envelopes", [job.job_id])[job.job_id].to_pandas()
    want = total["mx_max"].max() / static["mx_max"].max()
    f = stats.factors
    got = f[(f["job_id"] == job.job_id) & (f["moment"] == "mx_sag") & f["theta"].isna()]
    assert got["fdaf"].item() == pytest.approx(want, rel=1e-12)
    # the nominal truck's static differs: the drawn tractor mass changes the reference
    nominal = real_engine.static_envelopes(
        real_engine.build_model(r.bridge, job.vehicle, r.solver), job.path_offset)
    assert nominal.nodes_frame()["mx_max"].max() != static["mx_max"].max()


OWN = {"name": "own", "bridge": {"type": "plate", "element_size": 1.5},
       "road": {"approach": 20.0}, "seeds": 4, "root_seed": 2,
       "grid": {"paths": {"2": 0.0}, "speeds": [20.0]},
       "random": {"vehicle.trailer_mass": {"dist": "lognormal", "median": 31450.0, "cov": 0.15}}}
"""One scenario of four crossings with their own statics (random trailer mass)."""


@pytest.fixture(scope="module")
def own_store(tmp_path_factory) -> Path:
    store = tmp_path_factory.mktemp("own") / "store"
    _launch(OWN, store)
    return store


@pytest.mark.parametrize("chunk", ["one crossing", "default"])
def test_own_statics_read_in_blocks_give_the_tables_of_one_crossing_at_a_time(
        own_store, monkeypatch, chunk):
    # The block reading of crossings with their own statics against the reference: each
    # crossing paired with its own static and read alone (ScenarioJobs.pairs); blocks of one
    # crossing, then the first crossing and the other three in one block.
    (sj,) = scenario_jobs(api.open_store(own_store).jobs())
    assert sj.own_statics() and len(sj.totals) == 4
    if chunk == "one crossing":
        monkeypatch.setattr(scenario_stream, "CHUNK_VALUES", 1)
    blocks = compute_stats(own_store, write=False, n_boot=50)
    monkeypatch.setattr(ScenarioJobs, "own_statics", lambda self: False)
    reference = compute_stats(own_store, write=False, n_boot=50)
    for name in table_names():
        pd.testing.assert_frame_equal(getattr(blocks, name), getattr(reference, name),
                                      check_exact=True)
    assert len(blocks.factors) > 0 and len(blocks.design) > 0


@pytest.mark.slow
def test_a_corrupted_own_static_file_is_found_repaired_and_recomputed(tmp_path, mini_store):
    store = tmp_path / "store"
    shutil.copytree(mini_store, store)
    victim = sorted((store / "planes" / f"kind={STATIC}").glob("*.parquet"))[0]
    raw = bytearray(victim.read_bytes())
    raw[len(raw) // 2] ^= 0xFF
    victim.write_bytes(bytes(raw))
    result = _cli(["verify", store])
    assert result.exit_code == 1, result.output
    rel = victim.relative_to(store).as_posix()
    assert any(rel in ln for ln in result.stdout.splitlines() if ln.startswith("problem: "))
    result = _cli(["verify", "--repair", store])
    assert result.exit_code == 0 and "pending" in result.stdout, result.output
    assert not victim.exists() and not (store / "jobs" / f"{victim.stem}.json").exists()
    _launch(MINI, store)
    assert verify_store(store).ok
    assert_same_store(store, mini_store)


def test_a_compacted_store_keeps_the_own_statics(tmp_path, mini_store):
    store = tmp_path / "store"
    shutil.copytree(mini_store, store)
    compact_store(store)
    assert verify_store(store).ok
    assert_same_store(store, mini_store)
    st, ids = api.open_store(store), [r["job_id"] for r in api.open_store(store).records()]
    before = api.open_store(mini_store).read_job_tables("planes", ids, kind=STATIC)
    after = st.read_job_tables("planes", ids, kind=STATIC)
    assert all(before[j].equals(after[j]) for j in ids)


@pytest.mark.slow
def test_the_report_of_a_random_mass_campaign_shows_swept_and_random_parameters(
    tmp_path, mini_store
):
    out = tmp_path / "report"
    result = _cli(["report", mini_store, "--out", out])
    assert result.exit_code == 0, result.output
    for name in ("swept_bridge.length_fdaf.png", "swept_vehicle.type_fdaf.png",
                 "random_vehicle.tractor_mass_fdaf.png", "rank_correlations.csv"):
        assert (out / name).is_file(), name
    html = (out / "report.html").read_text(encoding="utf-8")
    assert "Rank correlations of the random parameters" in html and "spearman_rho" in html
    assert "95 % confidence interval of the mean over seeds" in html
    corr = pd.read_csv(out / "rank_correlations.csv")
    assert set(corr["parameter"]) == {"vehicle.tractor_mass"}
    assert set(corr["quantity"]) == {"fdaf", "daf_ref"} and (corr["n"] == 8).all()
    assert corr["spearman_rho"].between(-1, 1).all() and corr["p_value"].between(0, 1).all()
    summary = pd.read_csv(out / "summary.csv")
    assert {"bridge.length", "vehicle.type"} <= set(summary.columns)


def test_a_campaign_without_sweeps_keeps_the_store_layout():
    plan = make_plan(load_config(SMOKE))
    assert SWEPT not in store_meta(plan, plan.seeds)
    for table, schema in SCHEMAS.items():
        assert table_schema(table, {}) is schema
