"""The compiled kernels against the numpy reference code they replace, and the exact mode
shapes along wheel lines against the sparse load matrices.

The references here are the project's own numpy implementations, which are tested against
the study's equations (10)-(11), Wood and Armer's rules and closed-form Newmark solutions in
test_planes.py and test_newmark.py; these tests hold the compiled loops to them.
"""

from __future__ import annotations

import numpy as np
import pytest

from campaign import engine
from campaign.physics.compiled import kernels
from campaign.physics.moments.planes import plane_angles, plane_envelopes, wood_armer_envelopes
from campaign.physics.params import BeamParams, PlateParams, RoadParams, SolverParams, TruckParams
from campaign.physics.solvers.newmark import Newmark, integrate_time_varying
from tests.test_newmark import _coupled_truck


def _histories(seed: int = 3, n_t: int = 400, n_nodes: int = 57):
    """Smooth moment histories with every sign and branch of the Wood-Armer rules (kN m/m)."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, n_t)[:, None]
    amp = rng.uniform(-80.0, 120.0, (3, 1, n_nodes))
    phase = rng.uniform(0.0, 1.0, (3, 1, n_nodes))
    mx, my, mxy = amp * np.sin(np.pi * (t + phase)) + rng.normal(0.0, 2.0, (3, n_t, n_nodes))
    return mx, my, 0.7 * mxy


def test_the_compiled_kernels_are_installed_and_used():
    # numba is a dependency on this platform: a silent fall-back would leave them untested.
    assert kernels.enabled()
    assert kernels.name() == "compiled"


def test_the_environment_switch_selects_the_numpy_reference(numpy_kernels):
    assert kernels.name() == "numpy"


@pytest.mark.parametrize(("step", "quarters"), [(1, True), (2, False), (4, False), (5, True)])
@pytest.mark.slow
def test_compiled_plane_sweep_equals_the_float64_numpy_sweep(monkeypatch, step, quarters):
    # 1 and 5 degrees split into four equal quarters (the quarter sweep), 2 and 4 do not (the
    # general compiled sweep)
    mx, my, mxy = _histories()
    theta = plane_angles(step)
    assert kernels.quarter_grid(theta) == quarters
    fast = plane_envelopes(mx, my, mxy, theta)
    monkeypatch.setenv(kernels.KERNELS_ENV, "numpy")
    ref = plane_envelopes(mx, my, mxy, theta, dtype=np.float64)
    scale = np.abs(np.stack([mx, my, mxy])).max()
    for got, want in zip(fast, ref, strict=True):
        # both float64; the two forms differ only in the order of a few roundings: 1e-13
        np.testing.assert_allclose(got, want, rtol=0.0, atol=1e-13 * scale)


def test_the_quarter_grid_is_recognised_exactly():
    assert kernels.quarter_grid(np.arange(180.0))
    assert not kernels.quarter_grid(np.arange(179.0))
    assert not kernels.quarter_grid(np.arange(0.0, 180.0, 2.0))  # 45 / 2 is not whole
    assert not kernels.quarter_grid(np.arange(180.0) + 0.5)
    assert not kernels.quarter_grid(np.zeros(0))


def test_non_finite_histories_are_refused_by_the_compiled_sweeps():
    mx, my, mxy = _histories()
    mx[3, 4] = np.nan
    for step in (1, 2):
        with pytest.raises(ValueError, match="finite"):
            plane_envelopes(mx, my, mxy, plane_angles(step))


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_a_crossings_non_finite_histories_are_refused(bad):
    # the envelopes take finiteness from the extremes (max and min show a NaN or an infinity)
    # and only then let the sweeps skip their own check
    model = engine.build_model(PlateParams(n_x=6, n_y=6), TruckParams(), SolverParams(dt=0.01))
    outputs = np.ones((40, 3 * model.system.bridge.node_x.size + model.system.n_probe))
    engine.envelopes_from_outputs(model, outputs)
    outputs[7, 11] = bad
    with pytest.raises(ValueError, match="finite"):
        engine.envelopes_from_outputs(model, outputs)


def test_compiled_wood_armer_envelopes_are_the_numpy_ones_exactly(monkeypatch):
    mx, my, mxy = _histories(seed=5)
    mx[:, :5] = -np.abs(mx[:, :5]) - 10.0  # hogging in x: the mx* < 0 branch
    my[:, 5:10] = -np.abs(my[:, 5:10]) - 10.0  # the my* < 0 branch
    fast = wood_armer_envelopes(mx, my, mxy)
    monkeypatch.setenv(kernels.KERNELS_ENV, "numpy")
    ref = wood_armer_envelopes(mx, my, mxy)
    assert fast.keys() == ref.keys()
    for key in ref:
        np.testing.assert_array_equal(fast[key], ref[key], err_msg=key)


def test_compiled_newmark_equals_the_transition_recurrence(monkeypatch):
    m, c, k, f, n_truck = _coupled_truck(300)
    rng = np.random.default_rng(1)
    x0, v0 = rng.normal(0, 1e-3, f.shape[1]), rng.normal(0, 1e-2, f.shape[1])
    scheme = Newmark(0.002)
    x_fast, v_fast = integrate_time_varying(m, c, k, f, x0, v0, scheme, n_fixed=n_truck)
    monkeypatch.setenv(kernels.KERNELS_ENV, "numpy")
    x_ref, v_ref = integrate_time_varying(m, c, k, f, x0, v0, scheme, n_fixed=n_truck)
    # one pivoted elimination per step against batched block inverses: round-off only
    np.testing.assert_allclose(x_fast, x_ref, rtol=0.0, atol=1e-10 * np.abs(x_ref).max())
    np.testing.assert_allclose(v_fast, v_ref, rtol=0.0, atol=1e-10 * np.abs(v_ref).max())


@pytest.mark.slow
def test_a_crossing_with_either_kernels_gives_the_same_envelopes(monkeypatch):
    model = engine.build_model(PlateParams(), TruckParams(), SolverParams())
    fast, _ = engine.crossing_envelopes(model, 1.5, 20.0, RoadParams(), np.random.default_rng(7))
    monkeypatch.setenv(kernels.KERNELS_ENV, "numpy")
    ref, _ = engine.crossing_envelopes(model, 1.5, 20.0, RoadParams(), np.random.default_rng(7))
    scale = max(np.abs(ref.mn_max).max(), np.abs(ref.mn_min).max())
    # the numpy plane sweep is float32: below 1e-6 of the moment magnitude (planes.py)
    for name in ("mn_max", "mn_min", "mnt_max", "mnt_min"):
        np.testing.assert_allclose(getattr(fast, name), getattr(ref, name), rtol=0.0,
                                   atol=1e-6 * scale, err_msg=name)
    for key in ref.wood_armer:
        np.testing.assert_allclose(fast.wood_armer[key], ref.wood_armer[key], rtol=1e-9,
                                   atol=1e-9 * scale, err_msg=key)
    for key, (hi, lo) in ref.extremes.items():
        np.testing.assert_allclose(fast.extremes[key][0], hi, rtol=1e-9, atol=1e-9 * scale)
        np.testing.assert_allclose(fast.extremes[key][1], lo, rtol=1e-9, atol=1e-9 * scale)


@pytest.mark.parametrize("kernel", ["compiled", "numpy"])
@pytest.mark.parametrize("kind", ["plate", "beam"])
def test_mode_shapes_along_wheel_lines_equal_the_load_matrices(monkeypatch, kind, kernel):
    if kernel == "numpy":
        monkeypatch.setenv(kernels.KERNELS_ENV, "numpy")
    params = PlateParams() if kind == "plate" else BeamParams()
    system = engine.build_model(params, TruckParams(), SolverParams()).system
    bridge, shapes = system.bridge, system.modes.shapes
    rng = np.random.default_rng(2)
    x = rng.uniform(-1.0, bridge.length + 1.0, (200, 4))
    x[0] = [0.0, bridge.length, 0.5 * bridge.length, 0.5]  # supports, element boundaries
    y = np.array([1.0, 2.75, 1.0, 2.75]) if kind == "plate" else np.zeros(4)
    ys = np.unique(y)
    lines, index = system.mode_lines(ys), np.searchsorted(ys, y)
    py = np.broadcast_to(y, x.shape).ravel()
    for dx, matrix in ((0, bridge.load_matrix), (1, bridge.load_matrix_dx)):
        want = (matrix(x.ravel(), py).T @ shapes).reshape(*x.shape, -1)
        got = lines.at(x, index, dx=dx)
        # a cubic per element through four points is the element's own cubic: round-off
        np.testing.assert_allclose(got, want, rtol=0.0, atol=1e-12 * np.abs(want).max())
        assert np.all(got[(x < 0.0) | (x > bridge.length)] == 0.0)


def test_compiled_line_values_equal_the_numpy_gather(monkeypatch):
    # the compiled loop and the numpy gather + einsum sum the same four products per output
    # in a different order: round-off only; both give exact zeros off the bridge
    system = engine.build_model(PlateParams(), TruckParams(), SolverParams()).system
    rng = np.random.default_rng(5)
    x = rng.uniform(-2.0, system.bridge.length + 2.0, (300, 6))
    x[0] = [0.0, system.bridge.length, 4.5, 0.5, -1e-12, system.bridge.length + 1e-12]
    ys = np.array([0.5, 3.0, 7.25])
    lines, index = system.mode_lines(ys), np.array([0, 1, 2, 0, 1, 2])
    for dx in (0, 1):
        fast = lines.at(x, index, dx=dx)
        with monkeypatch.context() as m:
            m.setenv(kernels.KERNELS_ENV, "numpy")
            ref = lines.at(x, index, dx=dx)
        assert fast.shape == ref.shape == (300, 6, system.modes.omega.size)
        np.testing.assert_allclose(fast, ref, rtol=0.0, atol=1e-14 * np.abs(ref).max())
        assert np.all(fast[(x < 0.0) | (x > system.bridge.length)] == 0.0)


def test_compiled_coupled_matrices_equal_the_numpy_ones(monkeypatch):
    from campaign.physics.solvers import modal_solver
    from campaign.physics.solvers.interaction import kinematics

    model = engine.build_model(PlateParams(), TruckParams(), SolverParams())
    road = engine.road_for(model, RoadParams(), np.random.default_rng(4), 20.0)
    kin = kinematics(model.vehicle, model.system.bridge.length, model.y_centre(1.5), 20.0,
                     model.solver.dt, RoadParams().approach, road, model.solver.free_vibration)
    wm = modal_solver._wheel_modes(model.system, kin.x[::7], kin.y)
    assert np.count_nonzero(wm.phi) > 0
    fast = modal_solver._coupled_matrices(model.system, model.vehicle, wm, 20.0)
    monkeypatch.setenv(kernels.KERNELS_ENV, "numpy")
    ref = modal_solver._coupled_matrices(model.system, model.vehicle, wm, 20.0)
    for got, want in zip(fast, ref, strict=True):
        # the same sums over the wheels in another order: round-off of the largest entry
        np.testing.assert_allclose(got, want, rtol=0.0, atol=1e-12 * np.abs(want).max())


def test_the_coupled_steps_by_blocks_equal_the_stored_matrices():
    # coupled_newmark forms each step's modal blocks as it takes the step and eliminates the
    # vehicle's DOFs through the constant vehicle block (a Schur complement of the modes);
    # the stored-matrix path (coupled_matrices, then newmark_time_varying) solves the whole
    # K* of each step. The same steps: they agree to round-off, the last matrices exactly.
    from campaign.physics.bridges.bridge import modal_damping_ratios
    from campaign.physics.solvers import modal_solver
    from campaign.physics.solvers.interaction import kinematics

    model = engine.build_model(PlateParams(), TruckParams(), SolverParams())
    system, vehicle = model.system, model.vehicle
    road = engine.road_for(model, RoadParams(), np.random.default_rng(9), 15.0)
    kin = kinematics(vehicle, system.bridge.length, model.y_centre(1.5), 15.0,
                     model.solver.dt, RoadParams().approach, road, model.solver.free_vibration)
    wm = modal_solver._wheel_modes(system, kin.x[::3], kin.y)
    assert np.count_nonzero(wm.phi) > 0
    mc, cc, kc = modal_solver._coupled_matrices(system, vehicle, wm, 15.0)
    rng = np.random.default_rng(1)
    n_s, n = wm.phi.shape[0], mc.shape[0]
    f = rng.normal(0.0, 1e4, (n_s, n))
    x0, v0 = rng.normal(0.0, 1e-3, n), rng.normal(0.0, 1e-2, n)
    scheme = model.scheme
    x_ref, v_ref = kernels.newmark_time_varying(mc, cc, kc, f, x0, v0, scheme.a0, scheme.a1)
    om = system.modes.omega
    zeta = modal_damping_ratios(om, system.alpha, system.beta)
    x, v, k_last, c_last = kernels.coupled_newmark(
        mc, wm.phi, wm.dphi, vehicle.kt, vehicle.ct, vehicle.tyre_matrix(), om, zeta,
        vehicle.K, vehicle.C, 15.0, f, x0, v0, scheme.a0, scheme.a1)
    for got, want in ((x, x_ref), (v, v_ref)):
        np.testing.assert_allclose(got, want, rtol=0.0, atol=1e-11 * np.abs(want).max())
    assert np.array_equal(k_last, kc[-1]) and np.array_equal(c_last, cc[-1])


def test_the_low_rank_coupled_steps_equal_the_dense_elimination():
    # coupled_newmark_low_rank solves each step's Schur complement as a diagonal plus the
    # wheels' terms (Woodbury) and never forms the modal blocks; coupled_newmark eliminates
    # them densely. On the 8 + 10 + 8 m deck (every wheel on it at once for a while): the same
    # steps to round-off, the last matrices exactly.
    from campaign.physics.solvers import modal_solver
    from campaign.physics.solvers.interaction import kinematics

    model = engine.build_model(PlateParams(length=26.0, spans=(8.0, 10.0, 8.0), n_x=26,
                                           n_y=9), TruckParams(), SolverParams())
    system, vehicle = model.system, model.vehicle
    assert not system.first_release
    road = engine.road_for(model, RoadParams(), np.random.default_rng(5), 20.0)
    kin = kinematics(vehicle, system.bridge.length, model.y_centre(1.5), 20.0,
                     model.solver.dt, RoadParams().approach, road, model.solver.free_vibration)
    wm = modal_solver._wheel_modes(system, kin.x, kin.y)
    assert np.all(np.any(wm.phi != 0.0, axis=2), axis=1).any()
    mc, om, zeta = modal_solver._coupling(system, vehicle)
    rng = np.random.default_rng(2)
    n = mc.shape[0]
    f = modal_solver._coupled_loads(vehicle, wm, kin.r, kin.r_dot)
    x0, v0 = rng.normal(0.0, 1e-3, n), rng.normal(0.0, 1e-2, n)
    args = (mc, wm.phi, wm.dphi, vehicle.kt, vehicle.ct, vehicle.tyre_matrix(), om, zeta,
            vehicle.K, vehicle.C, 20.0, f, x0, v0, model.scheme.a0, model.scheme.a1)
    x_ref, v_ref, k_ref, c_ref = kernels.coupled_newmark(*args)
    x, v, k_last, c_last = kernels.coupled_newmark_low_rank(*args)
    for got, want in ((x, x_ref), (v, v_ref)):
        np.testing.assert_allclose(got, want, rtol=0.0, atol=1e-11 * np.abs(want).max())
    assert np.array_equal(k_last, k_ref) and np.array_equal(c_last, c_ref)


def test_the_one_span_square_deck_keeps_the_dense_coupled_steps():
    # the low-rank steps run on the continuous and skew decks; the one-span deck at skew 0
    # keeps the first release's arithmetic
    coarse = {"n_x": 9, "n_y": 9}
    plain = engine.build_model(PlateParams(**coarse), TruckParams(), SolverParams())
    skew = engine.build_model(PlateParams(skew=20.0, **coarse), TruckParams(), SolverParams())
    assert plain.system.first_release and not skew.system.first_release


def test_the_loaded_rows_and_modal_products_equal_the_dense_product():
    # blocks of steps, each over the rows of its nonzero weights, then the modes' product added
    # in place: the dense product's terms without its zeros
    from campaign.physics.solvers import modal_solver

    rng = np.random.default_rng(4)
    n_k, n_m, n_out, n_s = 70, 20, 301, 203
    rows = rng.normal(size=(n_k, n_out))
    modes = rng.normal(size=(n_out, n_m))
    weights = np.zeros((n_k, n_s))
    for t in range(n_s):  # a few moving loads' basis points
        weights[(np.arange(4) + t // 8) % n_k, t] = rng.normal(size=4)
    modal = rng.normal(size=(n_s, n_m))
    out = np.empty((n_out, n_s))
    modal_solver._loaded_rows_product(rows, weights, out)
    np.testing.assert_allclose(out, rows.T @ weights, rtol=1e-13, atol=1e-13)
    modal_solver._add_modal_outputs(modes, modal, out)
    np.testing.assert_allclose(out, rows.T @ weights + modes @ modal.T, rtol=1e-13, atol=1e-12)


def test_compiled_linear_recurrence_equals_the_scan_and_the_plain_loop():
    # the approach and the free vibration: x_{n+1} = T x_n + g_n with a stable T (spectral
    # radius < 1, as the trapezoidal rule gives for a damped system) over 2500 steps
    from campaign.physics.solvers.newmark import linear_scan

    rng = np.random.default_rng(5)
    q, _ = np.linalg.qr(rng.normal(size=(30, 30)))
    t = q @ np.diag(rng.uniform(0.5, 0.999, 30)) @ q.T
    x0, g = rng.normal(size=30), rng.normal(size=(2499, 30))
    loop = [x0]
    for gi in g:
        loop.append(t @ loop[-1] + gi)
    fast = kernels.linear_recurrence(t, x0, g)
    assert fast.shape == (2500, 30)
    scale = np.abs(loop).max()
    np.testing.assert_allclose(fast, np.array(loop), rtol=0.0, atol=1e-12 * scale)
    np.testing.assert_allclose(fast, linear_scan(t, x0, g), rtol=0.0, atol=1e-12 * scale)
