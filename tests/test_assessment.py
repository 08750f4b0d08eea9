"""The assessment's physics and array maths: permanent-load moments against the Levy series,
layer capacities against the hand stress block, rating factors, the streamed quantile and the
probability of exceedance against an empirical count."""

from __future__ import annotations

import math

import numpy as np
import pytest

from campaign.analysis.rating import (
    FACTOR_SETS,
    INSERTION_KEEP,
    beta_index,
    design_permanent,
    exceedance,
    factor_set,
    fitted_sf,
    fold_largest,
    over_crossings,
    plane_capacity,
    rating_factor,
    upper_quantile_keep,
)
from campaign.config.assessment_block import AssessmentConfig
from campaign.physics.bridges.levy import levy_moments
from campaign.physics.bridges.permanent_loads import (
    GRAVITY,
    beam_permanent_moments,
    plate_permanent_moments,
)
from campaign.physics.bridges.plate import Rigidities
from campaign.physics.moments.capacity import LayerSection, layer_moment, stress_block_moment
from campaign.physics.params import BeamParams, PlateParams
from campaign.stats.assessment_stream import AssessmentReduction, MarginScratch, _smallest_margins

STUDY = PlateParams()  # study Table 1: 9 m x 9 m x 0.45 m, 0.5 m mesh
SURFACING, EDGE = 2.4, 5.0  # kN/m^2, kN/m


@pytest.fixture(scope="module")
def permanent():
    return plate_permanent_moments(STUDY, SURFACING, EDGE, EDGE)


def _levy(p, q, x, y, edges=(0.0, 0.0)):
    return levy_moments(Rigidities.from_params(p), p.length, p.width, q, x, y, *edges)


def test_permanent_moments_match_the_levy_series(permanent):
    """FE self-weight + edge loads, and surfacing, against the Levy series of the plate simply
    supported on x = 0, L and free along y = 0, W (Timoshenko & Woinowsky-Krieger 1959, sec. 86).
    Tolerance: 1 % of the largest |m_x| at every node off the two support lines (the nodal
    recovery at the support lines averages one element's corner values)."""
    p, pm = STUDY, permanent
    inner = (pm.x > 1e-6) & (pm.x < p.length - 1e-6)
    own = p.density * p.depth * GRAVITY / 1000.0  # kN/m^2
    for group, q, edges in ((pm.dead, own, (EDGE, EDGE)), (pm.surfacing, SURFACING, (0, 0))):
        ref = _levy(p, q, pm.x, pm.y, edges)
        scale = np.abs(ref["mx"]).max()
        for k in ("mx", "my", "mxy"):
            assert np.abs(group[k] - ref[k])[inner].max() < 0.01 * scale, k


def test_levy_series_is_close_to_q_l2_over_8_at_midspan():
    """Statics: the midspan m_x integrated over the width is (q W + p0 + p1) L^2 / 8 exactly for
    a deck on two end supports; the Levy series gives it to 0.1 % (Simpson over 201 points),
    and its centre value is within 5 % of q L^2 / 8 (Poisson coupling of the free sides)."""
    p = STUDY
    y = np.linspace(0.0, p.width, 201)
    ref = _levy(p, 10.0, np.full_like(y, p.length / 2), y, (4.0, 6.0))
    h = y[1] - y[0]
    w = np.ones_like(y)
    w[1:-1:2], w[2:-1:2] = 4.0, 2.0
    total = h / 3.0 * (w @ ref["mx"])
    assert total == pytest.approx((10.0 * p.width + 10.0) * p.length**2 / 8.0, rel=1e-3)
    plain = _levy(p, 10.0, np.array([p.length / 2]), np.array([p.width / 2]))["mx"][0]
    assert plain == pytest.approx(10.0 * p.length**2 / 8.0, rel=0.05)


def test_fe_midspan_moment_integrates_to_the_static_total(permanent):
    """The FE midspan m_x over the width (trapezoid rule on the 0.5 m mesh) against the exact
    (q W + p0 + p1) L^2 / 8 of a deck on two end supports, within 0.5 %."""
    p, pm = STUDY, permanent
    mid = np.isclose(pm.x, p.length / 2)
    own = p.density * p.depth * GRAVITY / 1000.0
    dead = np.trapezoid(pm.dead["mx"][mid], pm.y[mid])
    assert dead == pytest.approx((own * p.width + 2 * EDGE) * p.length**2 / 8, rel=5e-3)
    surf = np.trapezoid(pm.surfacing["mx"][mid], pm.y[mid])
    assert surf == pytest.approx(SURFACING * p.width * p.length**2 / 8, rel=5e-3)


def test_beam_permanent_moment_is_w_l2_over_8():
    """Simply supported beam under a uniform line load: M(L/2) = w L^2 / 8. Hermite elements
    give the exact nodal deflections and slopes; their linear element moments at a node exceed
    the exact moment by the element's fixed-end moment w h^2 / 12, so the nodal value is
    w L^2 / 8 + w h^2 / 12, within 1e-9."""
    b = BeamParams()
    pm = beam_permanent_moments(b, SURFACING, EDGE, EDGE, width=9.0)
    mid = np.argmin(np.abs(pm.x - b.length / 2))
    h = b.length / b.n_elements
    for got, w in ((pm.dead["mx"][mid], b.mass_per_length * GRAVITY / 1000.0 + 2 * EDGE),
                   (pm.surfacing["mx"][mid], SURFACING * 9.0)):
        assert got == pytest.approx(w * b.length**2 / 8 + w * h**2 / 12, rel=1e-9)


def test_layer_capacity_matches_the_hand_stress_block():
    """25 mm bars at 150 mm, cover 40 mm, h = 450 mm, C35/45, B500, gamma_c 1.5, gamma_s 1.15,
    alpha_cc 1.0 (EN 1992-1-1 3.1.7(3): lambda 0.8, eta 1.0; 3.1.6(1): fcd = alpha_cc fck /
    gamma_c): by hand A_s = 3272.5 mm^2/m, d = 397.5 mm, x = A_s fyd / (0.8 fcd b) = 76.22 mm,
    M = A_s fyd (d - 0.4 x) = 522.19 kN m/m. concreteproperties within 0.1 %."""
    fcd, fyd = 1.0 * 35.0 / 1.5, 500.0 / 1.15
    s = LayerSection(450.0, 25.0, 150.0, 40.0, fcd, fyd)
    area = math.pi * 25.0**2 / 4 * 1000 / 150
    x = area * fyd / (0.8 * 1.0 * fcd * 1000)
    assert x == pytest.approx(76.22, abs=0.01)
    hand = area * fyd * (397.5 - 0.4 * x) / 1e6
    assert hand == pytest.approx(522.19, abs=0.01)
    assert stress_block_moment(s) == pytest.approx(hand, rel=1e-12)
    assert layer_moment(s) == pytest.approx(hand, rel=1e-3)
    light = LayerSection(450.0, 16.0, 200.0, 65.0, fcd, fyd)  # the transverse bottom layer
    assert layer_moment(light) == pytest.approx(stress_block_moment(light), rel=1e-3)


def test_an_over_reinforced_layer_and_a_layer_outside_the_slab_are_refused():
    with pytest.raises(ValueError, match="does not yield"):
        stress_block_moment(LayerSection(200.0, 40.0, 75.0, 30.0, 35 / 1.5, 500 / 1.15))
    with pytest.raises(ValueError, match="outside"):
        layer_moment(LayerSection(100.0, 20.0, 150.0, 95.0, 35 / 1.5, 500 / 1.15))


def test_plane_capacity_design_action_and_rating_factor():
    theta = np.array([0.0, 45.0, 90.0])
    assert plane_capacity(400.0, 100.0, theta) == pytest.approx([400.0, 250.0, 100.0])
    f = FACTOR_SETS["en1990_str"]
    # a relieving permanent moment takes gamma_G,inf = 1.0 (EN 1990 Table A2.4(B))
    design = design_permanent(np.array([100.0, -20.0]), np.array([10.0, -5.0]), f)
    assert design == pytest.approx([1.35 * 110.0, -25.0])
    rf = rating_factor(np.array([400.0, 400.0]), np.array([148.5, 0.0]), np.array([100.0, 0.0]))
    assert rf[0] == pytest.approx((400.0 - 148.5) / 100.0)
    assert np.isnan(rf[1])  # the face is not loaded by the traffic on that plane
    assert factor_set({"dead": 1.1, "surfacing": 1.2, "traffic": 1.3}).traffic == 1.3


def test_the_streamed_quantile_equals_numpys_over_every_crossing():
    """The reduction keeps only the largest values the quantile needs; blocks of crossings in
    any split give numpy's linear quantile exactly."""
    rng = np.random.default_rng(3)
    values = rng.gumbel(size=(137, 4, 5))
    block = AssessmentConfig.model_validate({"capacity": {"moments": dict.fromkeys(
        ("mx_bottom", "my_bottom", "mx_top", "my_top"), 1.0)}, "quantile": 0.95})
    red = AssessmentReduction(block, {}, len(values))
    later = AssessmentReduction(block, {}, len(values))
    for start in range(0, 100, 17):
        red._fold_top("bottom", values[start : min(start + 17, 100)])
    later._fold_top("bottom", values[100:])
    red.extend(later)
    assert red.top["bottom"].shape[0] == upper_quantile_keep(137, 0.95) == 8
    np.testing.assert_allclose(red.characteristic("bottom"), np.quantile(values, 0.95, axis=0),
                               rtol=0, atol=1e-12)


@pytest.mark.parametrize("keep", [1, 6, INSERTION_KEEP, INSERTION_KEEP + 1, 60])
def test_the_kept_largest_values_are_the_sorted_samples_top(keep):
    """Both ways of folding (insertion up to INSERTION_KEEP, partition beyond) keep exactly the
    largest values of every column, whatever the blocks, ties included."""
    rng = np.random.default_rng(keep)
    values = np.round(rng.gumbel(size=(97, 3, 4)), 1).astype(np.float32)  # with ties
    kept = None
    for start in range(0, 97, 11):
        kept = fold_largest(kept, values[start:start + 11], keep)
    np.testing.assert_array_equal(np.sort(kept, axis=0)[::-1],
                                  np.sort(values, axis=0)[::-1][:keep])


def test_the_smallest_margins_in_reused_scratch_are_the_margins_formula():
    """One crossing at a time in buffers kept between blocks: each crossing's smallest margin
    and its place are those of rating.margins over all planes and nodes (+inf where no plane
    is loaded), bit for bit; a pickled scratch travels without its buffers."""
    import pickle

    from campaign.analysis.rating import margins

    rng = np.random.default_rng(5)
    reserve = rng.uniform(50.0, 400.0, size=(6, 9))
    total = rng.normal(0.0, 80.0, size=(7, 6, 9))
    total[3] = -np.abs(total[3])  # a crossing that never loads this face
    scratch = MarginScratch()
    for sign in (1.0, -1.0):
        low, arg = _smallest_margins(reserve, total, sign, scratch)
        ref = margins(reserve, 0.0, sign * total).reshape(len(total), -1)
        np.testing.assert_array_equal(arg, ref.argmin(axis=1))
        np.testing.assert_array_equal(low, ref.min(axis=1))
    assert np.isinf(_smallest_margins(reserve, total, 1.0, scratch)[0][3])
    assert pickle.loads(pickle.dumps(scratch)).buffers is None


def test_the_closed_form_survival_function_is_scipys():
    """fitted_sf against scipy.stats' gumbel_r and genextreme sf (1e-12), inside and outside a
    GEV's support."""
    from scipy import stats

    x = np.linspace(-3.0, 3.0, 61)
    for c in (-0.3, 0.0, 0.25):
        p = {"shape": np.array(c), "loc": np.array(0.2), "scale": np.array(0.7)}
        np.testing.assert_allclose(fitted_sf("gev", p, x),
                                   stats.genextreme.sf(x, c, loc=0.2, scale=0.7), atol=1e-12)
    p = {"shape": np.array(np.nan), "loc": np.array(0.2), "scale": np.array(0.7)}
    np.testing.assert_allclose(fitted_sf("gumbel", p, x),
                               stats.gumbel_r.sf(x, loc=0.2, scale=0.7), atol=1e-12)
    assert beta_index(0.0182) == pytest.approx(-stats.norm.ppf(0.0182), rel=1e-12)


def test_probability_of_exceedance_agrees_with_an_empirical_count():
    """20,000 margins whose negation is Gumbel (loc -1.6, scale 0.15: P(margin < 1) =
    1 - exp(-exp(-(-1 + 1.6) / 0.15)) = 1.82 %): the GEV fit's p within 15 % of the empirical
    fraction below 1, and the exact value inside its bootstrap interval."""
    rng = np.random.default_rng(11)
    margins = -rng.gumbel(-1.6, 0.15, size=20_000)
    exact = -math.expm1(-math.exp(-(-1.0 + 1.6) / 0.15))
    e = exceedance(margins, 1.0e6, n_boot=200)
    assert e["empirical"] == pytest.approx(np.mean(margins < 1.0))
    assert e["p"] == pytest.approx(e["empirical"], rel=0.15)
    assert e["p_low"] <= exact <= e["p_high"]
    assert e["beta"] == pytest.approx(2.09, abs=0.1)  # -Phi^-1(0.0182) = 2.093
    assert over_crossings(1e-3, 1000) == pytest.approx(1 - (1 - 1e-3) ** 1000)
    assert np.isnan(exceedance(np.array([1.2, 1.3]), 10.0)["p"])
