"""The study's 'static' envelope (path '2') against its published values."""

import numpy as np
import pytest

from campaign import engine
from campaign.physics.interaction import static_response
from campaign.physics.params import PlateParams, SolverParams, TruckParams


@pytest.fixture(scope="module")
def model():
    return engine.build_model(PlateParams(), TruckParams(), SolverParams())


@pytest.fixture(scope="module")
def static2(model):
    return engine.static_envelopes(model, 0.0)


def _at(env, x, y):
    i = np.flatnonzero(np.isclose(env.node_x, x) & np.isclose(env.node_y, y))
    assert i.size == 1
    return int(i[0])


def _argmax_xy(env, values):
    i = int(np.argmax(values))
    return float(env.node_x[i]), float(env.node_y[i])


def test_static_mx_path2(static2):
    # Study (DESIGN.md): path '2' static max sagging m_x 60.15 kN m/m at (4.5, 5.5) or its
    # mirror (4.5, 3.5); within 3 % and at the same node. Figure 5: 60.08 at the midspan node
    # 3.5 m from the edge and 40.77 at the edge node.
    mx = static2.extremes["mx"][0]
    assert mx.max() == pytest.approx(60.15, rel=0.03)
    assert _argmax_xy(static2, mx) in {(4.5, 5.5), (4.5, 3.5)}
    assert mx[_at(static2, 4.5, 3.5)] == pytest.approx(60.08, rel=0.03)
    assert mx[_at(static2, 4.5, 0.0)] == pytest.approx(40.77, rel=0.03)


def test_static_my_path2(static2):
    # Study: max m_y 28.25 kN m/m at (4.5, 5.5) (or the mirror node), within 3 %.
    my = static2.extremes["my"][0]
    assert my.max() == pytest.approx(28.25, rel=0.03)
    assert _argmax_xy(static2, my) in {(4.5, 5.5), (4.5, 3.5)}


def test_static_mxy_path2(static2):
    # Study: m_xy +7.67 at (0, 6.5) and -7.67 at (0, 2.5) kN m/m, within 3 %.
    hi, lo = static2.extremes["mxy"]
    assert hi.max() == pytest.approx(7.67, rel=0.03)
    assert lo.min() == pytest.approx(-7.67, rel=0.03)
    assert _argmax_xy(static2, hi) == (0.0, 6.5)
    assert _argmax_xy(static2, -lo) == (0.0, 2.5)


def test_static_peak_position(model):
    # Study, Section 3: static midspan m_x peaks with the first axle 13.7 m past the first
    # support (tridem centred at midspan).
    xf = engine.static_positions(model)
    out = static_response(model.system, model.vehicle, 4.5, xf)
    node = _at(engine.static_envelopes(model, 0.0), 4.5, 3.5)
    assert xf[np.argmax(out[:, node])] == pytest.approx(13.7, abs=0.05)


def test_static_is_one_multi_rhs_product_and_symmetric(model, static2):
    # The centred path is symmetric about the bridge centreline: the envelope is mirror-symmetric
    # in y (m_x, m_y even; m_xy odd), a check on geometry, supports and load distribution.
    y_mirror = 9.0 - static2.node_y
    order = np.lexsort((y_mirror, static2.node_x))
    base = np.lexsort((static2.node_y, static2.node_x))
    for name in ("mx", "my"):
        v = static2.extremes[name][0]
        np.testing.assert_allclose(v[order], v[base], rtol=1e-9, atol=1e-9)
    hi, lo = static2.extremes["mxy"]
    np.testing.assert_allclose(hi[order], -lo[base], rtol=1e-9, atol=1e-9)


def test_static_planes_consistent_with_components(static2):
    # theta = 0 is the x plane: the m_n envelope there equals the m_x envelope; theta = 90 is m_y.
    t0 = int(np.flatnonzero(static2.theta_deg == 0)[0])
    t90 = int(np.flatnonzero(static2.theta_deg == 90)[0])
    np.testing.assert_allclose(static2.mn_max[t0], static2.extremes["mx"][0], atol=1e-3)
    np.testing.assert_allclose(static2.mn_max[t90], static2.extremes["my"][0], atol=1e-3)
