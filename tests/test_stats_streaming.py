"""The streamed statistics of a nine-scenario store against the all-in-memory computation.

The reference is the pandas path: the whole store read with ``pandas.read_parquet``, then
:func:`job_factors`, :func:`node_daf`, :func:`seed_statistics`, :func:`design_moments`,
:func:`design_planes` and :func:`critical_orientations` on whole tables (the definitions the
statistics had before they were streamed, unchanged). The streamed path reads each scenario's
crossings in blocks and writes the tables a scenario at a time; it must give the same numbers
(round-off only: the bootstrap's matrix products group the samples differently), and the same
numbers again on a Dask cluster (``LocalCluster``, two worker processes).
"""

from __future__ import annotations

import platform
import shutil
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
import yaml
from distributed import LocalCluster
from typer.testing import CliRunner

from campaign import api, processes
from campaign.analysis.critical import critical_orientations
from campaign.analysis.cube import split_kinds
from campaign.analysis.design import design_moments, design_planes
from campaign.analysis.factors import job_factors, node_daf
from campaign.analysis.statistics import seed_statistics
from campaign.cli import app
from campaign.columns import FACTOR_VALUES, PLANE_MOMENTS, SCENARIO_KEYS
from campaign.errors import ReportError, StoreLockedError
from campaign.report import html as html_module
from campaign.report import render as render_module
from campaign.report.figures import theta_curves
from campaign.report.groups import figure_groups
from campaign.report.html import run_report
from campaign.report.render import draw_png
from campaign.report.small import static_shares
from campaign.stats import folder as sink_module
from campaign.stats import scenario_stream as scenario_module
from campaign.stats import stats_tables as tables_module
from campaign.stats.backends import stats_mapper
from campaign.stats.ci_precision import hw_column, precision_table
from campaign.stats.folder import TableSink, spool_tables
from campaign.stats.plane_stream import enveloped_factors
from campaign.stats.scenario_jobs import ScenarioJobs, scenario_jobs
from campaign.stats.scenario_stream import StatsParams, scenario_tables
from campaign.stats.stats_tables import (
    compute_stats,
    load_stats,
    process_mapper,
    stats_current,
    table_names,
)

SMOKE = Path(__file__).resolve().parents[1] / "configs" / "smoke.yaml"
SEEDS = 3
N_BOOT = 300
ROUND_OFF = 1e-12


@pytest.fixture(scope="module")
def store(tmp_path_factory) -> Path:
    """The study's nine scenarios (paths 1, 2, 3 x 15, 20, 25 m/s) on the smoke campaign's
    coarse plate, three seeds each."""
    cfg = yaml.safe_load(SMOKE.read_text())
    cfg["grid"]["paths"] = {"1": 1.5, "2": 0.0, "3": 3.0}
    cfg["grid"]["speeds"] = [15.0, 20.0, 25.0]
    root = tmp_path_factory.mktemp("nine") / "store"
    assert api.launch(cfg, jobs=2, seeds=SEEDS, store=root, progress=False).ok
    return root


@pytest.fixture(scope="module")
def reference(store) -> dict[str, pd.DataFrame]:
    """The tables computed on whole in-memory tables."""
    st = api.open_store(store)
    s_env, t_env = split_kinds(st.envelopes())
    s_pl, t_pl = split_kinds(st.planes())
    factors = job_factors(s_env, t_env, s_pl, t_pl)
    scen = list(SCENARIO_KEYS)
    nodes = pd.concat([node_daf(s_env, t_env), node_daf(s_pl, t_pl, over_theta=True)])
    return {
        "factors": factors,
        "summary": seed_statistics(factors, list(FACTOR_VALUES), [*scen, "moment", "theta"],
                                   n_boot=N_BOOT),
        "node_summary": seed_statistics(nodes, ["daf"], [*scen, "moment", "x", "y"],
                                        n_boot=N_BOOT),
        "critical": critical_orientations(s_pl),
        "design": design_moments(t_env, t_pl),
        "design_critical": critical_orientations(design_planes(t_pl), by=scen),
    }


def _sorted(frame: pd.DataFrame) -> pd.DataFrame:
    """Rows in the order of their text and coordinate columns, categorical keys as text, and
    columns by name (the in-memory tables put the keys in another order)."""
    frame = frame.assign(**{c: frame[c].astype(str) for c in frame.columns
                            if isinstance(frame[c].dtype, pd.CategoricalDtype)})
    keys = sorted(c for c in frame.columns if frame[c].dtype.kind in "OUT" or c in
                  ("speed", "theta", "x", "y", "seed", "damping_ratio"))
    return frame.sort_values(keys, ignore_index=True)[sorted(frame.columns)]


@pytest.fixture(scope="module")
def streamed(store) -> dict[str, pd.DataFrame]:
    tables = compute_stats(store, n_boot=N_BOOT)
    return {n: getattr(tables, n) for n in table_names()}


@pytest.mark.parametrize("name", ["factors", "summary", "node_summary", "critical", "design",
                                  "design_critical"])
@pytest.mark.slow
def test_streamed_tables_equal_the_in_memory_computation(streamed, reference, name):
    got, want = _sorted(streamed[name]), _sorted(reference[name])
    assert list(got.columns) == list(want.columns) and len(got) == len(want) > 0
    pd.testing.assert_frame_equal(got, want, check_dtype=False, rtol=ROUND_OFF, atol=ROUND_OFF)


def test_tables_are_written_a_scenario_at_a_time(store, streamed):
    # One row group per scenario here (each part is below PART_ROWS rows): each scenario's
    # part was appended when it was done.
    for name in ("factors", "summary", "node_summary", "design", "extremes"):
        assert pq.ParquetFile(store / "stats" / f"{name}.parquet").metadata.num_row_groups == 9
    assert stats_current(store)


@pytest.mark.slow
def test_blocks_of_crossings_do_not_change_the_tables(store, streamed, monkeypatch):
    # Blocks of one crossing each (one plane file's values) instead of all three at once.
    sj = scenario_jobs(api.open_store(store).jobs())[0]
    rows = len(pq.read_table(api.open_store(store).data_path("planes", "total",
                                                             sj.totals["job_id"][0])))
    monkeypatch.setattr(scenario_module, "CHUNK_VALUES", rows)
    small = compute_stats(store, n_boot=N_BOOT, write=False)
    for name in table_names():
        pd.testing.assert_frame_equal(getattr(small, name), streamed[name], check_exact=True)


@pytest.mark.skipif(platform.libc_ver()[0] != "glibc", reason="the heap settings are glibc's")
@pytest.mark.slow
def test_a_scenarios_blocks_run_with_freed_pages_reused(store, streamed, monkeypatch):
    # glibc takes the settings (mallopt returns 0 for a value it refuses, e.g. an mmap
    # threshold over its 32 MiB maximum) and its initial ones back after the block.
    with processes.freed_pages_reused() as took:
        assert took
    assert processes._set(processes.DEFAULT)
    # The blocks of every scenario are read within it, and the tables are the same exactly.
    entered = []

    @contextmanager
    def recorded():
        with processes.freed_pages_reused() as took:
            entered.append(took)
            yield took

    monkeypatch.setattr(scenario_module, "freed_pages_reused", recorded)
    again = compute_stats(store, n_boot=N_BOOT, write=False)
    assert entered == [True] * 9
    for name in table_names():
        pd.testing.assert_frame_equal(getattr(again, name), streamed[name], check_exact=True)


@pytest.mark.slow
def test_design_quantile_streamed(store):
    st = api.open_store(store)
    s_pl, t_pl = split_kinds(st.planes())
    _, t_env = split_kinds(st.envelopes())
    tables = compute_stats(store, n_boot=50, design_quantile=0.9, write=False)
    pd.testing.assert_frame_equal(_sorted(tables.design),
                                  _sorted(design_moments(t_env, t_pl, quantile=0.9)),
                                  check_dtype=False, rtol=ROUND_OFF, atol=ROUND_OFF)
    want = critical_orientations(design_planes(t_pl, quantile=0.9), by=list(SCENARIO_KEYS))
    pd.testing.assert_frame_equal(_sorted(tables.design_critical), _sorted(want),
                                  check_dtype=False, rtol=ROUND_OFF, atol=ROUND_OFF)


def test_extremes_table_per_scenario_and_moment(streamed):
    ext = streamed["extremes"]
    assert set(ext["method"]) == {"empirical", "gumbel", "gev"}
    assert len(ext) == 9 * 10 * 3  # scenarios x moment types x methods
    assert set(ext["n"]) == {SEEDS}


@pytest.mark.slow
def test_status_half_widths_are_the_summary_intervals(store, streamed):
    # The mean FDAF's interval of the summary with the default bootstrap, halved.
    summary = compute_stats(store, write=False).summary  # the default bootstrap
    fdaf = summary[(summary["moment"] == "mx_sag") & (summary["quantity"] == "fdaf")
                   & summary["theta"].isna()]
    prec = precision_table(api.open_store(store), ("mx_sag",))
    merged = prec.merge(fdaf, on=list(SCENARIO_KEYS))
    assert len(merged) == 9 and set(merged["seeds"]) == {SEEDS}
    np.testing.assert_allclose(merged[hw_column("mx_sag")],
                               (merged["ci_high"] - merged["ci_low"]) / 2, rtol=1e-12)
    result = CliRunner().invoke(app, ["status", str(store)])
    assert result.exit_code == 0, result.output
    header = result.stdout.splitlines()[1].split()
    assert header[-2:] == ["seeds", "hw_mx_sag"]
    rows = [ln.split() for ln in result.stdout.splitlines()[2:] if ln.split()[:1] == ["total"]]
    assert len(rows) == 9 and all(r[-2] == str(SEEDS) for r in rows)


def test_a_spooling_worker_spills_and_gives_the_same_tables(store, tmp_path):
    # With a spool directory a scenario's factor rows and node DAF go to files as its blocks
    # are reduced (one crossing a block here: many appends); the factors table comes back as
    # its Parquet file, the spilled files are gone, and every table is the in-memory one.
    sj = scenario_jobs(api.open_store(store).jobs())[0]
    params = StatsParams(n_boot=N_BOOT)
    want = scenario_tables(str(store), sj, params)
    spool = tmp_path / "spool"
    spool.mkdir()
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(scenario_module, "CHUNK_VALUES", 1)
        got = scenario_tables(str(store), sj, params, spool=str(spool))
    assert isinstance(got["factors"], Path)
    assert sorted(p.name for p in spool.iterdir()) == [got["factors"].name]
    pd.testing.assert_frame_equal(pd.read_parquet(got.pop("factors")),
                                  want.pop("factors"), check_exact=True)
    for name, frame in want.items():
        pd.testing.assert_frame_equal(got[name], frame, check_exact=True, obj=name)


def test_a_worker_without_the_store_fails_in_one_line(store, tmp_path):
    sj = scenario_jobs(api.open_store(store).jobs())[0]
    with pytest.raises(ReportError, match="file system"):
        scenario_tables(str(tmp_path), ScenarioJobs(sj.static, sj.totals), StatsParams())


@pytest.fixture(scope="module")
def cluster():
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=":0") as lc:
        yield lc


@pytest.mark.slow
def test_dask_statistics_equal_the_local_ones(store, streamed, cluster, tmp_path):
    with stats_mapper("dask", cluster.scheduler_address) as mapper:
        on_dask = compute_stats(store, n_boot=N_BOOT, write=False, mapper=mapper)
    for name in table_names():
        pd.testing.assert_frame_equal(getattr(on_dask, name), streamed[name], check_exact=True)


@pytest.fixture(scope="module")
def small_store(tmp_path_factory) -> Path:
    """Two scenarios of the smoke campaign (path 2 at 15 and 25 m/s), three seeds: the report's
    figures scale with the scenarios, the statistics' routing to the cluster does not."""
    cfg = yaml.safe_load(SMOKE.read_text())
    cfg["grid"]["speeds"] = [15.0, 25.0]
    root = tmp_path_factory.mktemp("two") / "store"
    assert api.launch(cfg, jobs=1, seeds=SEEDS, store=root, progress=False).ok
    return root


@pytest.mark.slow
def test_report_with_the_dask_backend(small_store, cluster, tmp_path):
    # A store without current statistics: `campaign report --backend dask` computes them on the
    # cluster, writes them, and they equal the local computation exactly.
    store = small_store
    assert not stats_current(store)
    result = CliRunner().invoke(app, ["report", str(store), "--out", str(tmp_path), "--backend",
                                      "dask", "--scheduler", cluster.scheduler_address])
    assert result.exit_code == 0, result.output
    assert stats_current(store) and (tmp_path / "report.html").is_file()
    local = compute_stats(store, write=False)
    for name in table_names():
        pd.testing.assert_frame_equal(pd.read_parquet(store / "stats" / f"{name}.parquet"),
                                      getattr(local, name), check_exact=True)
    assert local.factors["job_id"].nunique() == 2 * SEEDS


def test_bad_backend_for_the_report_is_a_one_line_error(store, tmp_path):
    result = CliRunner().invoke(app, ["report", str(store), "--out", str(tmp_path),
                                      "--backend", "cloud"])
    assert result.exit_code == 2 and len(result.stderr.strip().splitlines()) == 1
    assert "backend" in result.stderr and not any(tmp_path.iterdir())


@pytest.mark.slow
def test_local_processes_give_the_same_statistics(store, streamed):
    # `campaign report --jobs 2`: one scenario per local process, results in scenario order.
    tables = compute_stats(store, n_boot=N_BOOT, write=False, mapper=process_mapper(2))
    for name in table_names():
        pd.testing.assert_frame_equal(getattr(tables, name), streamed[name], check_exact=True)


@pytest.mark.slow
def test_the_last_scenario_in_parts_gives_the_same_tables(store, streamed, tmp_path):
    # Nine scenarios on two processes: the ninth is reduced in two parts, one per process, and
    # its tables are made from their reductions: exactly the tables of one pass, in memory and
    # written (spooled parts).
    def two(fn, items):
        return map(fn, items)

    two.workers = 2
    scenarios = scenario_jobs(api.open_store(store).jobs())
    plan = tables_module._plan(scenarios, 2)
    assert [i for i, _, whole in plan if not whole] == [8, 8]
    assert sum(len(sj.totals) for i, sj, _ in plan if i == 8) == len(scenarios[8].totals)
    in_memory = compute_stats(store, n_boot=N_BOOT, write=False, mapper=two)
    written = compute_stats(_stats_copy(store, tmp_path), n_boot=N_BOOT, mapper=two)
    for name in table_names():
        for got in (in_memory, written):
            pd.testing.assert_frame_equal(getattr(got, name), streamed[name], check_exact=True)


def test_the_report_reads_the_plane_rows_as_their_envelope(store, streamed):
    # The report's bounded-memory read of `factors`: every row but the per-crossing plane rows
    # as stored; those replaced by one row per scenario, moment and theta whose curves are those
    # of the whole table.
    path = store / "stats" / "factors.parquet"
    full, env = pd.read_parquet(path), enveloped_factors(path, store)
    assert pq.ParquetFile(path).num_row_groups > 1 and len(full) > len(env)
    plane = full["theta"].notna() & full["moment"].isin(list(PLANE_MOMENTS))
    kept = env[env["job_id"].notna()].reset_index(drop=True)
    want = full[~plane].reset_index(drop=True)
    pd.testing.assert_frame_equal(kept.drop(columns="seed"), want.drop(columns="seed"),
                                  check_exact=True)
    assert (kept["seed"] == want["seed"]).all()
    n_scen = full.groupby(["path", "speed"]).ngroups
    assert len(env) - len(kept) == n_scen * full[plane].groupby(["moment", "theta"]).ngroups
    for path, g in full.groupby("path"):
        for moment in PLANE_MOMENTS:
            static_f, total_f = theta_curves(g, moment)
            static_e, total_e = theta_curves(env[env["path"] == path], moment)
            pd.testing.assert_series_equal(static_e, static_f, check_exact=True)
            pd.testing.assert_frame_equal(total_e, total_f, check_exact=True)
    order = ["path", "speed", "moment", "theta"]
    shares = [static_shares(f).sort_values(order, ignore_index=True) for f in (env, full)]
    pd.testing.assert_frame_equal(*shares, check_exact=True)


@pytest.mark.slow
def test_the_report_on_two_processes_draws_the_same_figures(small_store, tmp_path, monkeypatch):
    # Figures drawn in worker processes (`--jobs 2`): the PNG bytes written are those of the
    # same recipes drawn in this process (the first figure of each group of the page, and the
    # last one: drawing every figure twice would double the test's time for no new case).
    groups = []

    def kept(ctx):
        groups.extend(figure_groups(ctx))
        return groups

    monkeypatch.setattr(html_module, "figure_groups", kept)
    run_report(small_store, out_dir=tmp_path, jobs=2)
    figures = [f for g in groups for f in g.figures]
    assert len(figures) >= 10 and sum(p.suffix == ".png" for p in tmp_path.iterdir()) == len(
        figures)
    chosen = {g.figures[0].name: g.figures[0] for g in groups if g.figures}
    chosen[figures[-1].name] = figures[-1]
    assert len(chosen) >= 4
    for name, fig in chosen.items():
        assert draw_png(fig.draw) == (tmp_path / name).read_bytes(), name
    # Titles at a fixed height (render.STYLE) are where matplotlib's own placement puts them:
    # the same PNG bytes without the setting.
    monkeypatch.setattr(render_module, "STYLE", {})
    for name, fig in chosen.items():
        assert draw_png(fig.draw) == (tmp_path / name).read_bytes(), name


def test_bad_jobs_for_the_report_is_a_one_line_error(store, tmp_path):
    result = CliRunner().invoke(app, ["report", str(store), "--out", str(tmp_path), "--jobs", "0"])
    assert result.exit_code == 2 and result.stderr.strip() == "error: --jobs: must be >= 1 (got 0)"
    assert not any(tmp_path.iterdir())


def _stats_copy(store: Path, tmp_path: Path) -> Path:
    """A copy of the store without its statistics."""
    copy = tmp_path / "copy"
    shutil.copytree(store, copy, ignore=shutil.ignore_patterns("stats"))
    return copy


@pytest.mark.slow
def test_tables_of_local_processes_travel_as_files(store, streamed, tmp_path):
    # `campaign report --jobs 2` writing the tables: each worker writes its scenario's tables to
    # the sink's spool directory and only their names come back; the stored tables are those
    # of one process, and nothing of the spool is left.
    copy = _stats_copy(store, tmp_path)
    written = compute_stats(copy, n_boot=N_BOOT, mapper=process_mapper(2))
    for name in table_names():
        pd.testing.assert_frame_equal(getattr(written, name), streamed[name], check_exact=True)
    assert stats_current(copy)
    assert [p.name for p in (copy / "stats").iterdir() if p.name.startswith(".")] == [".lock"]


@pytest.mark.slow
def test_row_groups_are_bounded_and_do_not_change_the_tables(store, streamed, tmp_path,
                                                             monkeypatch):
    # Row groups of at most PART_ROWS rows, both for tables written by this process and for
    # spooled ones (a mapper that is not this process's default spools; here it runs in this
    # process so that the smaller PART_ROWS holds in it too): the same tables, and the report's
    # enveloped read of a scenario split over row groups is the same.
    monkeypatch.setattr(sink_module, "PART_ROWS", 500)
    per_scenario = len(streamed["factors"]) // 9
    assert per_scenario > 2 * 500
    for mapper in (None, lambda fn, items: map(fn, items)):
        copy = _stats_copy(store, tmp_path / str(mapper is None))
        written = compute_stats(copy, n_boot=N_BOOT, mapper=mapper)
        for name in table_names():
            pd.testing.assert_frame_equal(getattr(written, name), streamed[name],
                                          check_exact=True)
        meta = pq.ParquetFile(copy / "stats" / "factors.parquet").metadata
        sizes = [meta.row_group(i).num_rows for i in range(meta.num_row_groups)]
        assert max(sizes) <= 500 and meta.num_row_groups >= 9 * 3
        pd.testing.assert_frame_equal(
            enveloped_factors(copy / "stats" / "factors.parquet", copy),
            enveloped_factors(store / "stats" / "factors.parquet", store), check_exact=True)


@pytest.mark.slow
def test_the_report_forms_the_plane_envelope_as_the_statistics_write_it(store, tmp_path,
                                                                         monkeypatch):
    # A load_stats(plane_envelope=True) that computes the tables forms the factors' envelope
    # from the row groups as they are written, without reading the table back: the same frame
    # as the read of the written file, for parts of this process and spooled ones, over many
    # row groups.
    monkeypatch.setattr(sink_module, "PART_ROWS", 500)
    for mapper in (None, lambda fn, items: map(fn, items)):
        copy = _stats_copy(store, tmp_path / str(mapper is None))
        with monkeypatch.context() as m:
            m.setattr(tables_module, "enveloped_factors", _no_read_back)
            tapped = load_stats(copy, mapper, plane_envelope=True, n_boot=N_BOOT)
        assert stats_current(copy)
        read = load_stats(copy, mapper, plane_envelope=True, n_boot=N_BOOT)  # read back now
        path = copy / "stats" / "factors.parquet"
        assert pq.ParquetFile(path).num_row_groups >= 9 * 3
        pd.testing.assert_frame_equal(tapped.factors, read.factors, check_exact=True)
        pd.testing.assert_frame_equal(tapped.factors, enveloped_factors(path, copy),
                                      check_exact=True)


def _no_read_back(*args, **kwargs):
    raise AssertionError("the factors table was read back")


def test_the_sink_takes_frames_and_spooled_files(tmp_path):
    # A later part's all-null column takes the table's type; a part of other columns is refused
    # and nothing is published.
    first = pd.DataFrame({"a": ["x", "y"], "b": [1.0, 2.0]})
    later = pd.DataFrame({"a": [None, None], "b": [3.0, 4.0]})
    with TableSink(["t"], tmp_path / "stats") as sink:
        sink.add({"t": first})
        sink.add(spool_tables({"t": later.copy()}, sink.spool))
        sink.commit(b"{}")
    got = pd.read_parquet(tmp_path / "stats" / "t.parquet")
    assert list(got.columns) == ["a", "b"] and got["b"].tolist() == [1.0, 2.0, 3.0, 4.0]
    assert got["a"][:2].tolist() == ["x", "y"] and got["a"][2:].isna().all()
    with pytest.raises(ValueError, match="other columns"), \
            TableSink(["t"], tmp_path / "other") as sink:
        sink.add({"t": first})
        sink.add(spool_tables({"t": first.rename(columns={"b": "c"})}, sink.spool))
    assert sorted(p.name for p in (tmp_path / "other").iterdir()) == [".lock"]


@pytest.mark.slow
def test_a_second_computation_waits_its_turn_and_the_next_clears_a_killed_ones_files(tmp_path):
    # The sink holds stats/.lock: another sink on the same directory stops at once with a
    # one-line error and touches nothing; the files a killed computation left (a temporary
    # table, a spool with a part in it) are removed by the next one, and only by it.
    directory = tmp_path / "stats"
    directory.mkdir()
    stale_tmp = directory / ".factors.parquet.123.abcdef01.tmp"
    stale_tmp.write_bytes(b"torn")
    stale_spool = directory / ".spool.123.abcdef01"
    stale_spool.mkdir()
    (stale_spool / "x.factors.parquet").write_bytes(b"part")
    frame = pd.DataFrame({"a": [1.0, 2.0]})
    with TableSink(["t"], directory) as sink:
        assert not stale_tmp.exists() and not stale_spool.exists()
        assert sink.spool.is_dir()
        with pytest.raises(StoreLockedError, match="another statistics computation") as err:
            TableSink(["t"], directory).__enter__()
        assert "\n" not in str(err.value) and sink.spool.is_dir()
        sink.add({"t": frame})
        sink.commit(b"{}")
    pd.testing.assert_frame_equal(pd.read_parquet(directory / "t.parquet"), frame)
    assert sorted(p.name for p in directory.iterdir()) == [".lock", "manifest.json", "t.parquet"]
    with TableSink(["t"], directory):  # the lock was released with the first sink
        pass
