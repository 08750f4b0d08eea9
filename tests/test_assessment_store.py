"""The assessment of a small store: rows of stats/assessment.parquet recomputed by hand from the
stored planes, the statistics and the capacity formula; a crossing's margin; the report's
section and its absence; bad input."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from campaign import api
from campaign.config.loading import validate_config
from campaign.errors import ConfigError
from campaign.physics.bridges.permanent_loads import plate_permanent_moments
from campaign.physics.moments.capacity import LayerSection, stress_block_moment
from campaign.physics.moments.planes import plane_moments
from campaign.physics.params import PlateParams
from campaign.report.html import run_report
from campaign.stats.stats_tables import compute_stats

ROOT = Path(__file__).resolve().parents[1]
SMOKE = ROOT / "configs" / "smoke.yaml"
BLOCK = {
    "surfacing": 2.4, "edge_loads": {"y0": 5.0, "y1": 3.0},
    "capacity": {"reinforcement": {
        "bottom_x": {"diameter": 25, "spacing": 150, "cover": 40},
        "bottom_y": {"diameter": 16, "spacing": 200, "cover": 65},
        "top_x": {"diameter": 16, "spacing": 200, "cover": 40},
        "top_y": {"diameter": 12, "spacing": 200, "cover": 56},
        "concrete": {"fck": 35}, "steel": {"fyk": 500}}},
    "factors": "en1990_str", "code_factor": 1.26, "quantile": 0.9, "crossings": 1.0e6,
}


def _config(**assessment) -> dict:
    cfg = yaml.safe_load(SMOKE.read_text())
    cfg["seeds"] = 4
    cfg["assessment"] = {**BLOCK, **assessment}
    return cfg


@pytest.fixture(scope="module")
def store(tmp_path_factory) -> Path:
    """configs/smoke.yaml (6 x 6 plate, one scenario) with four seeds and an assessment."""
    root = tmp_path_factory.mktemp("assess") / "store"
    assert api.launch(_config(), jobs=1, store=root, progress=False).ok
    return root


@pytest.fixture(scope="module")
def stats(store):
    return compute_stats(store, n_boot=200)


def _capacity(depth_mm: float, layer: dict) -> float:
    """The hand stress block of EN 1992-1-1 3.1.7 (C35/45, B500, gamma_c 1.5, gamma_s 1.15)."""
    return stress_block_moment(LayerSection(depth_mm, layer["diameter"], layer["spacing"],
                                            layer["cover"], 35.0 / 1.5, 500.0 / 1.15))


@pytest.mark.parametrize("pick", ["governing", "hogging", "skew"])
def test_a_row_recomputed_by_hand(store, stats, pick):
    a = stats.assessment
    row = {"governing": lambda: a.loc[a["rf_campaign"].idxmin()],
           "hogging": lambda: a[(a["face"] == "top") & (a["theta"] == 90)
                                & a["rf_code"].notna()].iloc[3],
           "skew": lambda: a[(a["theta"] == 37) & (a["x"] == 3.0)].iloc[0]}[pick]()
    sign = 1.0 if row["face"] == "bottom" else -1.0
    col = "mn_max" if sign > 0 else "mn_min"
    st = api.open_store(store)
    planes = st.planes()
    at = planes[(planes["x"] == row["x"]) & (planes["y"] == row["y"])
                & (planes["theta"] == row["theta"])]
    static = sign * at.loc[at["kind"] == "static", col].iloc[0]
    totals = sign * at.loc[at["kind"] == "total", col].to_numpy(float)
    bridge = PlateParams(**{k: v for k, v in st.records()[0]["params"]["bridge"].items()
                            if k != "type"})
    pm = plate_permanent_moments(bridge, 2.4, 5.0, 3.0)
    node = np.flatnonzero(np.isclose(pm.x, row["x"]) & np.isclose(pm.y, row["y"]))[0]
    dead, surf = (sign * plane_moments(*(g[k][node] for k in ("mx", "my", "mxy")),
                                       [row["theta"]])[0][0]
                  for g in (pm.dead, pm.surfacing))
    design = sum((1.35 if m > 0 else 1.0) * m for m in (dead, surf))  # EN 1990 A2.4(B)
    layers = BLOCK["capacity"]["reinforcement"]
    face = row["face"]
    t = np.radians(row["theta"])
    cap = (_capacity(450.0, layers[f"{face}_x"]) * np.cos(t) ** 2
           + _capacity(450.0, layers[f"{face}_y"]) * np.sin(t) ** 2)
    f = stats.factors
    moment = "mn_sag" if sign > 0 else "mn_hog"
    fdaf = np.quantile(f.loc[(f["moment"] == moment) & f["theta"].isna(), "fdaf"], 0.9)
    char = np.quantile(totals, 0.9)
    # stored planes are float32: 1e-6 relative; the library's capacity is within 1e-4 of hand
    tol = {"rel": 2e-4, "abs": 1e-6}
    assert row["m_traffic_static"] == pytest.approx(static, rel=1e-6)
    assert row["m_permanent"] == pytest.approx(dead + surf, **tol)
    assert row["m_permanent_design"] == pytest.approx(design, **tol)
    assert row["capacity"] == pytest.approx(cap, rel=2e-4)
    assert row["allowance_campaign"] == pytest.approx(fdaf, rel=1e-12)
    assert row["m_total_char"] == pytest.approx(char, rel=1e-6)
    for name, action in (("rf_code", 1.26 * static), ("rf_campaign", fdaf * static),
                         ("rf_total", char)):
        assert row[name] == pytest.approx((cap - design) / (1.35 * action), rel=5e-4), name
    assert row["rf_campaign_low"] <= row["rf_campaign"]


def test_every_node_plane_and_face_has_a_row(store, stats):
    a = stats.assessment
    assert len(a) == 49 * 180 * 2
    assert set(a["face"]) == {"bottom", "top"}
    for col in ("path", "speed", "road_class", "damping_ratio", "m_dead", "m_surfacing",
                "gamma_traffic", "allowance_code"):
        assert col in a


def test_a_crossings_margin_is_its_smallest_over_the_deck(store, stats):
    c = stats.assessment_crossings
    a = stats.assessment
    assert len(c) == 4 and set(c.columns) >= {"job_id", "margin", "x", "y", "theta", "face"}
    planes = api.open_store(store).planes()
    one = c.iloc[2]
    rows = planes[planes["job_id"] == one["job_id"]].sort_values(["theta", "x", "y"])
    best = np.inf
    for face, col, sign in (("bottom", "mn_max", 1.0), ("top", "mn_min", -1.0)):
        part = a[a["face"] == face].sort_values(["theta", "x", "y"])
        q = sign * rows[col].to_numpy(float)
        m = np.where(q > 0, (part["capacity"].to_numpy() - part["m_permanent"].to_numpy()) / q,
                     np.inf)
        best = min(best, m.min())
    # the table's capacity and permanent moment are float32: 1e-6 relative
    assert one["margin"] == pytest.approx(best, rel=1e-6)


@pytest.mark.slow  # two reports (about 20 s each on a busy machine)
def test_the_report_has_the_section_after_the_findings_and_leaves_it_out_on_request(
        store, stats, tmp_path):
    run_report(store, out_dir=tmp_path / "with", jobs=1)
    text = (tmp_path / "with" / "report.html").read_text(encoding="utf-8")
    order = [text.index(f'<section id="{s}"') for s in ("findings", "assessment", "figures")]
    assert order == sorted(order)
    assert "The smallest rating factor is" in text and "longitudinal/transverse-only" in text
    assert "What this probability leaves out" in text
    run_report(store, out_dir=tmp_path / "without", jobs=1, assessment=False)
    assert 'id="assessment"' not in (tmp_path / "without" / "report.html").read_text()


@pytest.mark.slow  # a report
def test_a_store_without_the_block_has_no_section_and_no_rows(store, stats, tmp_path):
    plain = tmp_path / "plain"
    shutil.copytree(store, plain, ignore=shutil.ignore_patterns("stats", "report"))
    meta = json.loads((plain / "campaign.json").read_text())
    del meta["config"]["assessment"]
    (plain / "campaign.json").write_text(json.dumps(meta))
    run_report(plain, out_dir=tmp_path / "out", jobs=1)
    assert 'id="assessment"' not in (tmp_path / "out" / "report.html").read_text()
    assert pd.read_parquet(plain / "stats" / "assessment.parquet").empty


@pytest.mark.parametrize(("change", "message"), [
    ({"capacity": {}}, "assessment.capacity: give either moments or reinforcement"),
    ({"factors": "en1990_geo"}, "assessment.factors"),
    ({"quantile": 1.5}, "assessment.quantile"),
    ({"surfacing": -1.0}, "assessment.surfacing"),
    ({"crossings": 0.5}, "assessment.crossings"),
    ({"width": 9.0}, "assessment.width: only for a beam"),
    ({"capacity": {"moments": {"mx_bottom": 1.0}}}, "assessment.capacity.moments.my_bottom"),
    ({"colour": "red"}, "assessment.colour"),
])
def test_bad_assessment_blocks_are_refused_naming_the_key(change, message):
    with pytest.raises(ConfigError, match=message.replace(".", r"\.")):
        validate_config(_config(**change))


def test_the_cli_exits_2_and_writes_nothing(tmp_path):
    cfg = _config(quantile=2.0)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(cfg))
    out = subprocess.run([sys.executable, "-m", "campaign", "launch", str(path), "--store",
                          str(tmp_path / "store")], capture_output=True, text=True,
                         cwd=tmp_path, check=False)
    assert out.returncode == 2
    assert "assessment.quantile" in out.stderr and len(out.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "store").exists()


@pytest.mark.slow  # a campaign of its own (about 20 s on a busy machine)
def test_a_random_bridge_gets_its_own_permanent_moments_and_capacity(tmp_path):
    """Random slab depth: every crossing has its own static, so its own self-weight moments and
    layer capacities; the crossings' margins are written, the node rows (which need one static
    per node) are not. A crossing's margin recomputed from its own bridge."""
    cfg = _config()
    cfg["seeds"] = 2
    cfg["random"] = {"bridge.depth": {"dist": "uniform", "low": 0.40, "high": 0.50}}
    root = tmp_path / "store"
    assert api.launch(cfg, jobs=1, store=root, progress=False).ok
    tables = compute_stats(root, n_boot=50)
    assert tables.assessment.empty
    c = tables.assessment_crossings
    assert len(c) == 2
    st = api.open_store(root)
    records = {r["job_id"]: r for r in st.records()}
    one = c.iloc[0]
    bridge = PlateParams(**{k: v for k, v in records[one["job_id"]]["params"]["bridge"].items()
                            if k != "type"})
    assert 0.40 <= bridge.depth <= 0.50 and bridge.depth != 0.45
    pm = plate_permanent_moments(bridge, 2.4, 5.0, 3.0)
    rows = st.planes()
    rows = rows[(rows["job_id"] == one["job_id"]) & (rows["kind"] == "total")]
    layers = BLOCK["capacity"]["reinforcement"]
    best = np.inf
    for face, col, sign in (("bottom", "mn_max", 1.0), ("top", "mn_min", -1.0)):
        cx, cy = (_capacity(bridge.depth * 1000, layers[f"{face}_{d}"]) for d in "xy")
        node = [np.flatnonzero(np.isclose(pm.x, x) & np.isclose(pm.y, y))[0]
                for x, y in zip(rows["x"], rows["y"], strict=True)]
        t = rows["theta"].to_numpy(float)
        g = {k: pm.dead[k][node] + pm.surfacing[k][node] for k in ("mx", "my", "mxy")}
        r = np.radians(t)
        perm = g["mx"] * np.cos(r) ** 2 + g["my"] * np.sin(r) ** 2 \
            - 2 * g["mxy"] * np.sin(r) * np.cos(r)  # the study's equation (10)
        cap = cx * np.cos(r) ** 2 + cy * np.sin(r) ** 2
        q = sign * rows[col].to_numpy(float)
        m = np.where(q > 0, (cap - sign * perm) / q, np.inf)
        best = min(best, m.min())
    assert one["margin"] == pytest.approx(best, rel=2e-4)  # library capacity vs hand: 1e-4


def test_a_beam_is_assessed_on_its_moment_over_the_given_breadth(tmp_path):
    """A beam (the whole deck): one plane (theta 0); surfacing and capacities per metre times
    ``width``; the midspan self-weight and edge-load moment is w L^2 / 8 plus the Hermite
    element's fixed-end moment w h^2 / 12 (see test_assessment.py)."""
    cfg = {"name": "beam", "bridge": {"type": "beam", "n_elements": 18},
           "road": {"approach": 20.0}, "grid": {"paths": {"2": 0.0}, "speeds": [20.0]},
           "seeds": 3, "root_seed": 1,
           "assessment": {"surfacing": 2.4, "edge_loads": {"y0": 5.0, "y1": 5.0}, "width": 9.0,
                          "capacity": {"moments": {"mx_bottom": 420.0, "my_bottom": 160.0,
                                                   "mx_top": 90.0, "my_top": 90.0}},
                          "code_factor": 1.26}}
    root = tmp_path / "store"
    assert api.launch(cfg, jobs=1, store=root, progress=False).ok
    a = compute_stats(root, n_boot=50).assessment
    assert set(a["theta"]) == {0} and len(a) == 2 * 19
    mid = a[(a["x"] == 4.5) & (a["face"] == "bottom")].iloc[0]
    b = api.open_store(root).records()[0]["params"]["bridge"]
    w, length, h = b["mass_per_length"] * 9.81 / 1000 + 10.0, b["length"], b["length"] / 18
    assert mid["m_dead"] == pytest.approx(w * length**2 / 8 + w * h**2 / 12, rel=1e-6)
    assert mid["capacity"] == pytest.approx(420.0 * 9.0)
    design = 1.35 * mid["m_permanent"]
    assert mid["rf_code"] == pytest.approx(
        (mid["capacity"] - design) / (1.35 * 1.26 * mid["m_traffic_static"]), rel=1e-5)


def test_the_small_tables_agree_with_the_node_rows(stats):
    """assessment_governing is the first smallest finite RF of each action over the node rows
    (and over theta 0 and 90 degrees); assessment_figures holds the per-node smallest
    rf_campaign and the RF of each action against theta at the governing node and face;
    assessment_exceedance holds the fits of the crossings' margins."""
    from campaign.analysis.rating import exceedance

    a, gov = stats.assessment, stats.assessment_governing.set_index("action")
    for action in ("rf_code", "rf_campaign", "rf_total"):
        row = a.loc[a[action].idxmin()]
        g = gov.loc[action]
        assert (g["rf"], g["x"], g["y"], g["theta"], g["face"]) == (
            row[action], row["x"], row["y"], row["theta"], row["face"])
        axes = a[a["theta"].isin([0, 90])]
        assert g["rf_axes"] == axes[action].min()
    fig = stats.assessment_figures
    low = a.groupby(["x", "y"])["rf_campaign"].min()
    got = fig[fig["kind"] == "map"].set_index(["x", "y"])["rf_campaign"]
    np.testing.assert_array_equal(got.sort_index().to_numpy(), low.sort_index().to_numpy())
    g = gov.loc["rf_campaign"]
    at = a[(a["x"] == g["x"]) & (a["y"] == g["y"]) & (a["face"] == g["face"])]
    curve = fig[fig["kind"] == "theta"]
    np.testing.assert_array_equal(curve["theta"].to_numpy(), np.sort(at["theta"].to_numpy()))
    np.testing.assert_array_equal(curve["rf_total"].to_numpy(),
                                  at.sort_values("theta")["rf_total"].to_numpy())
    fits = stats.assessment_exceedance.set_index("method")
    margins = stats.assessment_crossings["margin"].to_numpy(float)
    assert fits.loc["gev", "p"] == exceedance(margins, 1.0e6)["p"] or (
        np.isnan(fits.loc["gev", "p"]) and np.isnan(exceedance(margins, 1.0e6)["p"]))
    assert fits.loc["gumbel", "n_crossings"] == len(margins) == 4


def test_the_section_is_made_without_scipy(store, stats):
    """The report's process reads the small tables the statistics made: drawing up the section
    imports no scipy (scipy.special and scipy.stats stay in the statistics' processes)."""
    code = ("import json, sys; from pathlib import Path; "
            "from campaign.config.assessment_block import parse_assessment; "
            "from campaign.report.assessment_report import assessment_section; "
            f"root = Path({str(store)!r}); "
            "block = parse_assessment(json.loads((root / 'campaign.json').read_text())"
            "['config']['assessment']); "
            "section = assessment_section(root / 'stats', block); "
            "print(section is not None, any(m.startswith('scipy') for m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=ROOT, check=True)
    assert out.stdout.split() == ["True", "False"]


def test_the_node_rows_written_a_face_at_a_time_equal_the_rows_held_in_memory(store, stats):
    # the statistics' workers write each face's rows to their spool as it is made; computed
    # without writing, the rows are frames: both give the same table
    held = compute_stats(store, write=False, n_boot=200)
    pd.testing.assert_frame_equal(held.assessment, stats.assessment)
    for name in ("assessment_governing", "assessment_figures", "assessment_crossings"):
        pd.testing.assert_frame_equal(getattr(held, name), getattr(stats, name))


@pytest.mark.filterwarnings("error::RuntimeWarning")
def test_a_lean_store_gives_the_characteristic_total_only_where_every_crossing_kept_it(
        tmp_path):
    # a lean store keeps a crossing's moment on a plane only at the deck's largest: elsewhere
    # the quantile over the crossings is unknown (NaN, no warning), and so is rf_total
    cfg = _config()
    cfg["storage"] = {"planes": "lean"}
    root = tmp_path / "lean"
    assert api.launch(cfg, jobs=1, store=root, progress=False).ok
    a = compute_stats(root, write=False, n_boot=50).assessment
    known = np.isfinite(a["m_total_char"].to_numpy(float))
    assert 0 < known.sum() < len(a)
    assert np.isnan(a["rf_total"].to_numpy(float)[~known]).all()
    # where known, the value is a quantile of stored totals: at a node holding the deck's
    # largest sagging moment on its plane, at least the static moment
    bottom = a[(a["face"] == "bottom") & known]
    assert len(bottom) > 0
    assert (bottom["m_total_char"] >= 0.9 * bottom["m_traffic_static"]).all()
