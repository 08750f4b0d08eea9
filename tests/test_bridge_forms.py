"""Continuous and skew decks through the whole pipeline: solvers, a campaign over swept span
lists and a skew deck, the report's maps, and the hogging-over-a-pier finding; one span and
skew 0 giving the first release's results bit for bit."""

from __future__ import annotations

import hashlib
import platform

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from campaign.cli import app
from campaign.engine import model as engine
from campaign.physics.params import PlateParams, RoadParams, SolverParams
from campaign.report.deck_outline import DeckOutline, parse_spans, scenario_deck
from campaign.report.pier_findings import PIER_ACTION, pier_findings

CONFIG = """\
name: forms
bridge:
  type: plate
  element_size: 1.0
  skew: 30.0
road:
  approach: 10.0
grid:
  paths:
    "2": 0.0
  speeds: [20.0]
  bridge.spans: [[9.0], [8.0, 10.0, 8.0]]
solver:
  theta_step_deg: 30
  dt: 0.004
seeds: 1
root_seed: 7
"""


ONE_SPAN_DIGESTS = {
    "Haswell": "d6d793ed5cfcb8d273c93925f4fb2bd3a52cd5086469b3bd0bc169ebf1b8ef66",
    "SkylakeX": "2c5700a178208f3cd1ea555ede4da5ce78775db29215dc61ae19ff13c313b27e",
}
"""SHA-256 of the 9 m deck's envelopes (below) by OpenBLAS kernel family, at one BLAS thread
(as campaign jobs run): the code before continuous and skew decks existed (commit aec2086) gives
the same digest with numpy 2.4.6 and scipy 1.17.1. Other kernels sum in another order."""


def test_one_span_square_deck_bit_for_bit() -> None:
    # the 9 m deck's static and crossing envelopes, hashed, equal those of the code before
    # continuous and skew decks existed, on the BLAS kernels they were recorded with
    from threadpoolctl import threadpool_info, threadpool_limits

    from campaign.physics.compiled import kernels

    arch = next((i.get("architecture") for i in threadpool_info()
                 if i.get("internal_api") == "openblas"), None)
    if platform.machine() != "x86_64" or not kernels.enabled() or arch not in ONE_SPAN_DIGESTS:
        pytest.skip(f"digest recorded on x86_64 OpenBLAS {sorted(ONE_SPAN_DIGESTS)} kernels "
                    f"with the compiled kernels (here: {arch})")
    with threadpool_limits(1):
        digest = _one_span_digest()
    assert digest == ONE_SPAN_DIGESTS[arch]


def _one_span_digest() -> str:
    """SHA-256 of the 9 x 9 element deck's static and crossing envelopes (study truck, path 0,
    20 m/s, road seed 3)."""
    model = engine.build_model(PlateParams(n_x=9, n_y=9), "truck",
                               SolverParams(dt=0.004, theta_step_deg=10))
    digest = hashlib.sha256()
    static = engine.static_envelopes(model, 0.0)
    for k in ("mx", "my", "mxy"):
        for a in static.extremes[k]:
            digest.update(np.ascontiguousarray(a).tobytes())
    digest.update(static.mn_max.tobytes())
    digest.update(static.mnt_min.tobytes())
    total, _ = engine.crossing_envelopes(model, 0.0, 20.0, RoadParams(), np.random.default_rng(3))
    for k in ("mx", "my", "mxy"):
        for a in total.extremes[k]:
            digest.update(np.ascontiguousarray(a).tobytes())
    return digest.hexdigest()


def test_continuous_plate_modal_and_uncoupled_agree() -> None:
    # 8 + 10 + 8 m deck, 2 m mesh, smooth road: the modal solver with its static correction
    # and the study's uncoupled iteration give the same hogging and sagging envelopes within
    # 3 % of the largest
    p = PlateParams(length=26.0, spans=(8.0, 10.0, 8.0), n_x=13, n_y=4)
    road = RoadParams(road_class="smooth", approach=5.0)
    out = {}
    for method in ("modal", "uncoupled"):
        model = engine.build_model(p, "truck", SolverParams(method=method, dt=0.004,
                                                            theta_step_deg=30,
                                                            free_vibration=0.0))
        out[method], _ = engine.crossing_envelopes(model, 0.0, 20.0, road,
                                                   np.random.default_rng(0))
    for k in (0, 1):
        a, b = out["modal"].extremes["mx"][k], out["uncoupled"].extremes["mx"][k]
        np.testing.assert_allclose(a, b, atol=0.03 * np.abs(a).max())
    hog = out["modal"].extremes["mx"][1]
    pier = np.isin(np.round(out["modal"].node_x, 9), [8.0, 18.0])
    assert hog[pier].min() == hog.min() < 0.0  # hogging peaks over a pier


def test_deck_outline() -> None:
    deck = scenario_deck({"type": "plate", "length": 26.0, "width": 9.0, "skew": 0.0},
                         {"bridge.spans": "8+10+8", "bridge.skew": 30.0})
    assert deck.spans == (8.0, 10.0, 8.0) and deck.skew_deg == 30.0
    np.testing.assert_allclose(deck.corners()[2], [26.0 + 9.0 * np.tan(np.pi / 6), 9.0])
    np.testing.assert_allclose(deck.interior_supports(), [8.0, 18.0])
    assert parse_spans([9]) == (9.0,)
    assert scenario_deck({"type": "beam"}, {}) is None


def test_pier_finding_picks_the_pier_nodes() -> None:
    deck = DeckOutline((8.0, 8.0), 0.0, 4.0)
    design = pd.DataFrame({"path": "1", "speed": 20.0, "x": [4.0, 8.0, 8.0, 12.0],
                           "y": [2.0, 0.0, 2.0, 2.0], "mx_min": [-50.0, -10.0, -30.0, -5.0],
                           "mx_max": 1.0})
    nodes = pd.DataFrame({"path": "1", "speed": 20.0, "moment": "mx_hog", "quantity": "daf",
                          "x": [8.0], "y": [2.0], "mean": [1.1], "p95": [1.2]})
    out = pier_findings(design, nodes, lambda scen: deck)
    assert len(out) == 1
    row = out.iloc[0]
    assert row["action"] == PIER_ACTION and row["design"] == -30.0  # not the -50 off the pier
    assert (row["x"], row["y"], row["daf_mean"]) == (8.0, 2.0, 1.1)


def test_campaign_and_report_on_skew_continuous_decks(tmp_path) -> None:
    cfg = tmp_path / "forms.yaml"
    cfg.write_text(CONFIG, encoding="utf-8")
    store = tmp_path / "store"
    runner = CliRunner()
    launched = runner.invoke(app, ["launch", str(cfg), "--store", str(store), "-q"])
    assert launched.exit_code == 0, launched.output
    out = tmp_path / "report"
    reported = runner.invoke(app, ["report", str(store), "--out", str(out)])
    assert reported.exit_code == 0, reported.output
    assert "Over the interior supports the largest hogging" in reported.output
    piers = pd.read_csv(out / "piers.csv")
    assert list(piers["bridge.spans"]) == ["8+10+8"]
    deck = DeckOutline((8.0, 10.0, 8.0), 30.0, 9.0)
    xi = piers["x"] - deck.tan_skew * piers["y"]
    assert np.isclose(xi, 8.0).all() or np.isclose(xi, 18.0).all()
    assert (out / "static_2_9.png").exists() or any(out.glob("static_*9*.png"))
    assert any(out.glob("total_*8-10-8*.png"))
