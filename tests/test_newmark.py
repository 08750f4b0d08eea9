"""Newmark integration: closed-form single-DOF responses and the scan against the step loop."""

import numpy as np
import pytest

from campaign.physics.newmark import Newmark, _integrate_stepwise, integrate_linear, linear_scan
from campaign.physics.vehicles import articulated_truck


def test_linear_scan_equals_recurrence():
    rng = np.random.default_rng(0)
    t = rng.normal(size=(6, 6)) * 0.3
    x0 = rng.normal(size=6)
    g = rng.normal(size=(99, 6))
    x = [x0]
    for gi in g:
        x.append(t @ x[-1] + gi)
    np.testing.assert_allclose(linear_scan(t, x0, g), np.array(x), rtol=1e-10, atol=1e-12)


def test_scan_equals_step_loop_on_the_truck():
    # The trapezoidal scan and Newmark's effective-stiffness loop are the same scheme
    # (delta = 1/2, beta = 1/4); on the 15-DOF truck with a random road input they agree to
    # round-off over 3000 steps.
    v = articulated_truck()
    rng = np.random.default_rng(1)
    f = rng.normal(size=(3000, v.n_dof)) * 1e3
    scheme = Newmark(0.002)
    u0 = np.zeros(v.n_dof)
    ref = _integrate_stepwise(v.M, v.C, v.K, f, u0, u0, scheme)
    got = integrate_linear(v.M, v.C, v.K, f, u0, u0, scheme)
    for a, b in zip(got, ref, strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-8, atol=1e-9 * np.abs(b).max())


def test_free_vibration_period_elongation():
    # Undamped SDOF, constant average acceleration: no amplitude decay and the discrete
    # frequency is w_d = (2/dt) arctan(w dt / 2) (Hughes, The Finite Element Method, 9.3).
    w, dt = 2 * np.pi * 2.0, 0.01
    n = 2001
    u, _, _ = integrate_linear(
        np.eye(1), np.zeros((1, 1)), np.eye(1) * w**2, np.zeros((n, 1)), np.ones(1),
        np.zeros(1), Newmark(dt),
    )
    wd = 2 / dt * np.arctan(w * dt / 2)
    np.testing.assert_allclose(u[:, 0], np.cos(wd * dt * np.arange(n)), atol=1e-9)


def test_step_load_on_damped_sdof_reaches_static():
    # A suddenly applied constant force settles at F/k (statics), peak overshoot below 2 F/k.
    m, c, k, force = 10.0, 200.0, 4000.0, 100.0  # damping ratio 0.5: settled after 4 s
    n = 4000
    f = np.full((n, 1), force)
    u, _, _ = integrate_linear(np.eye(1) * m, np.eye(1) * c, np.eye(1) * k, f, np.zeros(1),
                               np.zeros(1), Newmark(0.001))
    assert u[-1, 0] == pytest.approx(force / k, rel=1e-4)
    assert u[:, 0].max() < 2 * force / k
