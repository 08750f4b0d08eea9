"""The lean store mode (``storage: {planes: lean}``, campaign.store.lean).

The same campaign is launched into a full and a lean store. Every statistics table both can
compute must be exactly equal (no tolerance: the lean rows are the full rows' values, and the
analysis takes the same maxima, nodes and reference values from them); what a lean store cannot
give is blank or absent, never wrong. Path '2' runs on the bridge's centreline, so its static
field is symmetric and its maxima tie between mirrored nodes: the ties must fall as in the full
store. Every command (verify, compact, to_xarray, --until-ci's precision, report) works on both.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
import yaml

from campaign import api
from campaign.columns import MOMENTS
from campaign.config.canonical import config_hash
from campaign.config.loading import validate_config
from campaign.errors import ConfigError
from campaign.report.html import run_report
from campaign.stats.ci_precision import precision_table
from campaign.stats.stats_tables import compute_stats
from campaign.store.compact import compact_store
from campaign.store.store import Store
from campaign.store.verify import verify_store

SMOKE = Path(__file__).resolve().parents[1] / "configs" / "smoke.yaml"
SEEDS = 3
DAF_MAX = ["daf_max", "daf_max_x", "daf_max_y"]
"""Factor columns a lean store leaves NaN for the plane types."""


def _config(mode: str, **extra) -> dict:
    cfg = yaml.safe_load(SMOKE.read_text())
    cfg["grid"] = {"paths": {"1": 1.5, "2": 0.0}, "speeds": [20.0]}
    return {**cfg, "storage": {"planes": mode}, **extra}


@pytest.fixture(scope="module")
def stores(tmp_path_factory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("lean")
    out = {}
    for mode in ("full", "lean"):
        out[mode] = root / mode
        assert api.launch(_config(mode), jobs=1, seeds=SEEDS, store=out[mode],
                          progress=False).ok
    return out


def _stats(store: Path):
    return compute_stats(Store(store), n_boot=200, write=False)


def _plane_rows(frame: pd.DataFrame) -> pd.Series:
    return ~frame["moment"].isin(list(MOMENTS))


def assert_same_stats(full, lean) -> None:
    """Every table a lean store computes equals the full store's, exactly."""
    # factors: every column but the plane types' largest DAF over the deck, which is NaN
    f, g = full.factors, lean.factors
    assert f.shape == g.shape and list(f.columns) == list(g.columns)
    same = [c for c in f.columns if c not in DAF_MAX]
    pd.testing.assert_frame_equal(f[same], g[same], check_exact=True)
    plane = _plane_rows(f)
    assert g.loc[plane, DAF_MAX].isna().all().all()
    pd.testing.assert_frame_equal(f.loc[~plane, DAF_MAX], g.loc[~plane, DAF_MAX],
                                  check_exact=True)
    # summary: every row but the plane types' daf_max rows (NaN in the lean store)
    lost = _plane_rows(full.summary) & (full.summary["quantity"] == "daf_max")
    keep = ~lost.to_numpy()
    pd.testing.assert_frame_equal(full.summary[keep].reset_index(drop=True),
                                  lean.summary[keep].reset_index(drop=True), check_exact=True)
    assert lean.summary.loc[lost.to_numpy(), "mean"].isna().all()
    # node statistics: the envelope types only
    node = full.node_summary[~_plane_rows(full.node_summary)].reset_index(drop=True)
    pd.testing.assert_frame_equal(node, lean.node_summary, check_exact=True)
    # design: the envelope and Wood-Armer columns; no design planes, no critical design rows
    pd.testing.assert_frame_equal(full.design[list(lean.design.columns)], lean.design,
                                  check_exact=True)
    assert "mn_max" in full.design and "mn_max" not in lean.design
    assert lean.design_critical.empty and not full.design_critical.empty
    for name in ("critical", "extremes"):
        pd.testing.assert_frame_equal(getattr(full, name), getattr(lean, name),
                                      check_exact=True)


def test_same_statistics(stores):
    assert_same_stats(_stats(stores["full"]), _stats(stores["lean"]))


def test_lean_files_are_small(stores):
    full = sorted((stores["full"] / "planes" / "kind=total").glob("*.parquet"))
    lean = sorted((stores["lean"] / "planes" / "kind=total").glob("*.parquet"))
    assert [p.name for p in full] == [p.name for p in lean] and len(lean) == 2 * SEEDS
    for f, g in zip(full, lean, strict=True):
        rows_f, rows_g = pq.read_metadata(f).num_rows, pq.read_metadata(g).num_rows
        assert rows_g < rows_f / 2  # 6 x 6 mesh: 49 nodes x 180 orientations in full
        # every kept value is the full store's value at that node and orientation
        a = pq.read_table(f).to_pandas().set_index(["x", "y", "theta"])
        b = pq.read_table(g).to_pandas().set_index(["x", "y", "theta"])
        for c in ("mn_max", "mn_min", "mnt_max", "mnt_min"):
            kept = b[c].dropna()
            assert len(kept) >= 180 and (a.loc[kept.index, c] == kept).all()
    static = sorted((stores["lean"] / "planes" / "kind=static").glob("*.parquet"))
    assert all(pq.read_metadata(p).num_rows == 49 * 180 for p in static)  # kept whole


def test_lean_files_the_same_whatever_jobs(stores, tmp_path):
    # one process encodes a lean crossing's files in its writer thread (its static reference
    # found in the job's thread), two workers encode them where the jobs ran: the same bytes
    assert api.launch(_config("lean"), jobs=2, seeds=SEEDS, store=tmp_path / "two",
                      progress=False).ok
    one = sorted(p.relative_to(stores["lean"]) for p in stores["lean"].glob("*/kind=*/*.parquet"))
    two = sorted(p.relative_to(tmp_path / "two") for p in (tmp_path / "two").glob("*/kind=*/*"))
    assert one == two and len(one) == 2 * (2 * SEEDS + 2)
    for f in one:
        assert (stores["lean"] / f).read_bytes() == (tmp_path / "two" / f).read_bytes(), f


def test_verify_compact_and_xarray(stores, tmp_path):
    lean = tmp_path / "lean"
    shutil.copytree(stores["lean"], lean)
    assert verify_store(lean).ok
    before = _stats(lean)
    compact_store(lean)
    assert verify_store(lean).ok
    assert_same_stats(_stats(stores["full"]), _stats(lean))
    pd.testing.assert_frame_equal(before.factors, _stats(lean).factors, check_exact=True)
    full_ds = Store(stores["full"]).to_xarray("total", "planes")
    lean_ds = Store(lean).to_xarray("total", "planes")
    assert lean_ds.attrs["planes"] == "lean" and lean_ds.sizes == full_ds.sizes
    for c in ("mn_max", "mnt_min"):
        a, b = full_ds[c].to_numpy(), lean_ds[c].to_numpy()
        kept = np.isfinite(b)
        assert 0 < kept.mean() < 0.5 and np.array_equal(a[kept], b[kept])
    env_f = Store(stores["full"]).to_xarray("total", "envelopes")
    env_l = Store(lean).to_xarray("total", "envelopes")
    assert np.array_equal(env_f["mx_max"].to_numpy(), env_l["mx_max"].to_numpy())


def test_precision_the_same(stores):
    """--until-ci's half-widths, of an envelope and a plane type, are the same in both."""
    moments = ("mx_sag", "mn_sag", "mnt_pos")
    full = precision_table(Store(stores["full"]), moments)
    lean = precision_table(Store(stores["lean"]), moments)
    pd.testing.assert_frame_equal(full, lean, check_exact=True)
    assert full[[f"hw_{m}" for m in moments]].notna().all().all()


@pytest.mark.slow
def test_report_says_what_lean_cannot_give(stores, tmp_path):
    text = run_report(stores["lean"], tmp_path / "report", jobs=1)
    assert "keeps lean planes" in text
    html = (tmp_path / "report" / "report.html").read_text()
    assert "keeps lean planes" in html and "storage: {planes: full}" in html


def test_storage_config():
    base = {"name": "x"}
    assert config_hash(validate_config(base)) == config_hash(
        validate_config({**base, "storage": {"planes": "full"}}))
    assert config_hash(validate_config(base)) != config_hash(
        validate_config({**base, "storage": {"planes": "lean"}}))
    with pytest.raises(ConfigError, match=r"storage\.planes: must be one of 'full' or 'lean'"):
        validate_config({**base, "storage": {"planes": "thin"}})
    with pytest.raises(ConfigError, match="storage"):
        validate_config({**base, "storage": {"plane": "lean"}})


def test_own_static_crossings_the_same(tmp_path):
    """Crossings of a random vehicle (each with its own static, kept whole) in both modes."""
    masses = {"vehicle.tractor_mass": {"dist": "normal", "mean": 4500.0, "cov": 0.1}}
    stats = {}
    for mode in ("full", "lean"):
        cfg = {**_config(mode, random=masses), "grid": {"paths": {"1": 1.5}, "speeds": [20.0]}}
        assert api.launch(cfg, jobs=1, seeds=2, store=tmp_path / mode, progress=False).ok
        stats[mode] = _stats(tmp_path / mode)
    assert_same_stats(stats["full"], stats["lean"])
    own = sorted((tmp_path / "lean" / "planes" / "kind=static").glob("*.parquet"))
    assert len(own) == 2 and all(pq.read_metadata(p).num_rows == 49 * 180 for p in own)


def test_until_ci_on_a_lean_store(tmp_path):
    """--until-ci adds the same rounds of seeds to a lean store as to a full one."""
    for mode in ("full", "lean"):
        cfg = {**_config(mode), "grid": {"paths": {"1": 1.5}, "speeds": [20.0]}}
        assert api.launch(cfg, jobs=1, seeds=2, store=tmp_path / mode, progress=False,
                          until_ci=1e-6, max_seeds=4, until_moments="mn_sag").ok
    metas = [Store(tmp_path / m).meta()["until_ci"] for m in ("full", "lean")]
    assert metas[0] == metas[1] and metas[0]["scenarios"][0]["seeds"] == 4
