"""The coupled modal solver: vehicle and modal bridge integrated together (Newmark), with the
static correction of the truncated modes (mode acceleration method), so the moments under the
wheels converge with few modes. Free vibration after the last axle leaves is one linear recurrence.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg.blas import dgemm

from campaign.physics.bridges.bridge import modal_damping_ratios
from campaign.physics.compiled import kernels
from campaign.physics.solvers.interaction import (
    BridgeSystem,
    Kinematics,
    Response,
    approach_response,
    check_finite,
)
from campaign.physics.solvers.newmark import Newmark, integrate_linear, integrate_time_varying
from campaign.physics.vehicles.vehicle_model import Vehicle


@dataclass(frozen=True, eq=False)
class _WheelModes:
    """Mode shapes (and their x-slopes) under every wheel at every step (n_s, n_w, n_m)."""

    phi: np.ndarray
    dphi: np.ndarray


def _wheel_modes(system: BridgeSystem, x: np.ndarray, y: np.ndarray) -> _WheelModes:
    """Mode shapes of ``system`` at wheel positions x (n_s, n_w) on lines y (n_w,)."""
    ys = np.unique(y)
    lines, index = system.mode_lines(ys), np.searchsorted(ys, y)
    return _WheelModes(lines.at(x, index), lines.at(x, index, dx=1))


def _coupling(system: BridgeSystem, vehicle: Vehicle):
    """Mass (n, n) of modal bridge + vehicle, and the modes' circular frequencies and damping
    ratios (n_m,)."""
    om = system.modes.omega
    n_m = om.size
    n = n_m + vehicle.n_dof
    mc = np.zeros((n, n))
    mc[:n_m, :n_m] = np.eye(n_m)
    mc[n_m:, n_m:] = vehicle.M
    return mc, om, modal_damping_ratios(om, system.alpha, system.beta)


def _coupled_matrices(system: BridgeSystem, vehicle: Vehicle, wm: _WheelModes, speed: float):
    """Mass (n, n), damping and stiffness (n_s, n, n) of modal bridge + vehicle, n = n_m + n_v.

    The tyres couple them: F = P + kt (u_d - w_b + r) + ct (u_d' - w_b' - v dw_b/dx + r'),
    with w_b = Phi_w q under each wheel.
    """
    mc, om, zeta = _coupling(system, vehicle)
    n_m, n_s, n = om.size, wm.phi.shape[0], mc.shape[0]
    e, kt, ct = vehicle.tyre_matrix(), vehicle.kt, vehicle.ct
    qq, uu = slice(0, n_m), slice(n_m, n)
    if kernels.enabled():
        kc, cc = kernels.coupled_matrices(wm.phi, wm.dphi, kt, ct, e, om, zeta, vehicle.K,
                                          vehicle.C, speed)
        return mc, cc, kc
    kc = np.zeros((n_s, n, n))
    cc = np.zeros((n_s, n, n))
    ptk = np.einsum("twm,w->tmw", wm.phi, kt)
    ptc = np.einsum("twm,w->tmw", wm.phi, ct)
    kc[:, qq, qq] = np.diag(om**2) + ptk @ wm.phi + speed * ptc @ wm.dphi
    cc[:, qq, qq] = np.diag(2 * zeta * om) + ptc @ wm.phi
    kc[:, qq, uu] = -ptk @ e
    cc[:, qq, uu] = -ptc @ e
    kc[:, uu, qq] = np.swapaxes(kc[:, qq, uu], 1, 2) - speed * np.einsum(
        "wd,w,twm->tdm", e, ct, wm.dphi
    )
    cc[:, uu, qq] = np.swapaxes(cc[:, qq, uu], 1, 2)
    kc[:, uu, uu] = vehicle.K
    cc[:, uu, uu] = vehicle.C
    return mc, cc, kc


def _coupled_loads(vehicle: Vehicle, wm: _WheelModes, r: np.ndarray, r_dot: np.ndarray):
    """Right-hand side (n_s, n_m + n_v): wheel loads on the modes, road input on the vehicle."""
    g = vehicle.kt * r + vehicle.ct * r_dot
    on_modes = np.einsum("twm,tw->tm", wm.phi, vehicle.static_load + g)
    return np.concatenate([on_modes, -g @ vehicle.tyre_matrix()], axis=1)


def _tyre_forces(vehicle: Vehicle, wm: _WheelModes, speed: float, q, qd, u, ud, r, r_dot):
    """Tyre forces (n_s, n_w) (N, downward) from the coupled states."""
    e = vehicle.tyre_matrix()
    wb = np.einsum("twm,tm->tw", wm.phi, q)
    wb_dot = np.einsum("twm,tm->tw", wm.phi, qd) + speed * np.einsum("twm,tm->tw", wm.dphi, q)
    return (vehicle.static_load + vehicle.kt * (u @ e.T - wb + r)
            + vehicle.ct * (ud @ e.T - wb_dot + r_dot))


def _corrected_outputs(system: BridgeSystem, wm: _WheelModes, x: np.ndarray, y: np.ndarray,
                       force: np.ndarray, q: np.ndarray, dt: float) -> np.ndarray:
    """Outputs (n_s, n_out): kept modes plus the static response of the truncated ones.

    The truncated modes respond quasi-statically, lagged by their stiffness-proportional
    damping: q_i = (f_i - beta w_i^2 q_i') / w_i^2 ~ f_i / w_i^2 - beta f_i' / w_i^2 (first
    order in 1 / w_i), i.e. a correction -beta d/dt of the residual static response.
    """
    on = (x >= 0.0) & (x <= system.bridge.length)
    ys = np.unique(y)
    lines = system.lines(ys)
    q_static = np.einsum("twm,tw->tm", wm.phi, force * on) / system.modes.omega**2
    # static - beta d/dt static + (q - q_static + beta d/dt q_static) Phi^T: the time derivative
    # acts on the load weights (n_basis, n_s) and the modal coordinates (n_s, n_m), not on the
    # outputs.
    beta = system.beta
    weights = lines.weights(x, np.searchsorted(ys, y), force)
    weights -= beta * np.gradient(weights, dt, axis=1)
    modal = q - q_static + beta * np.gradient(q_static, dt, axis=0)
    out = np.empty((system.output_modes.shape[0], weights.shape[1]))
    if not system.first_release:
        _loaded_rows_product(system.influence_rows(ys), weights, out)
        _add_modal_outputs(system.output_modes, modal, out)
        return out.T
    # after the last step a load weight touches (the free vibration) only the modes act
    loaded = np.flatnonzero(np.any(weights != 0.0, axis=0))
    n_loaded = int(loaded[-1]) + 1 if loaded.size else 0
    np.matmul(system.output_operator(ys),
              np.concatenate([weights[:, :n_loaded], modal[:n_loaded].T]), out=out[:, :n_loaded])
    np.matmul(system.output_modes, modal[n_loaded:].T, out=out[:, n_loaded:])
    return out.T


BLOCK_STEPS = 32
"""Steps (columns) of a block of :func:`_loaded_rows_product`; the last block takes the
remainder (up to twice as many)."""


def _loaded_rows_product(rows: np.ndarray, weights: np.ndarray, out: np.ndarray) -> None:
    """out = rows^T @ weights, by blocks of consecutive steps, each over its nonzero weights.

    A wheel touches the four basis points of one element per step, so in a block of a few
    steps most rows of ``weights`` are zero: each block's product takes only the rows with a
    nonzero weight in the block (gathered into one buffer), which is the dense product without
    its zero terms.

    Parameters
    ----------
    rows : ndarray (n_k, n_out)
        Outputs per unit weight, contiguous rows (:meth:`BridgeSystem.influence_rows`).
    weights : ndarray (n_k, n_s)
        Load basis weights of every step.
    out : ndarray (n_out, n_s)
        Written with the outputs of every step.
    """
    n_s = weights.shape[1]
    edges = [*range(0, BLOCK_STEPS * max(n_s // BLOCK_STEPS, 1), BLOCK_STEPS), n_s]
    picked = np.empty_like(rows)
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        keep = np.flatnonzero(np.any(weights[:, a:b] != 0.0, axis=1))
        sub = np.take(rows, keep, axis=0, out=picked[: keep.size])
        np.matmul(sub.T, weights[keep, a:b], out=out[:, a:b])


def _add_modal_outputs(output_modes: np.ndarray, modal: np.ndarray, out: np.ndarray) -> None:
    """out += output_modes @ modal^T in one product (BLAS dgemm with beta = 1 on ``out``).

    Parameters
    ----------
    output_modes : ndarray (n_out, n_m)
        Outputs per unit modal coordinate.
    modal : ndarray (n_s, n_m)
        Modal coordinates of every step.
    out : ndarray (n_out, n_s), C-contiguous
        Added to in place.
    """
    # out^T (n_s, n_out) is Fortran-ordered: dgemm updates it in place
    dgemm(1.0, modal, output_modes.T, beta=1.0, c=out.T, overwrite_c=True)


def solve_modal(system: BridgeSystem, vehicle: Vehicle, kin: Kinematics,
                scheme: Newmark) -> Response:
    """Coupled vehicle + modal bridge, Newmark, with the static correction of truncated modes."""
    u_app, v_app, _, fmin_app = approach_response(vehicle, kin, scheme)
    steps = np.arange(u_app.shape[0] - 1, kin.t.size)  # row 0: the state ending the approach
    xs, r, rd = kin.x[steps], kin.r[steps], kin.r_dot[steps]
    n_m = system.modes.omega.size
    wm = _wheel_modes(system, xs, kin.y)
    if kin.wheel_speed is not None:  # v_w dphi: each wheel's slope term at its own speed
        wm = _WheelModes(wm.phi, wm.dphi * (kin.wheel_speed / kin.speed)[None, :, None])
    fc = _coupled_loads(vehicle, wm, r, rd)
    x0 = np.concatenate([np.zeros(n_m), u_app[-1]])
    v0 = np.concatenate([np.zeros(n_m), v_app[-1]])
    x_all, v_all = _integrate_coupled(system, vehicle, wm, kin.speed, fc, x0, v0, scheme)
    check_finite(x_all, "modal response")
    q, qd, u, ud = x_all[:, :n_m], v_all[:, :n_m], x_all[:, n_m:], v_all[:, n_m:]
    force = _tyre_forces(vehicle, wm, kin.speed, q, qd, u, ud, r, rd)
    rec = slice(1, None)
    wm_rec = _WheelModes(wm.phi[rec], wm.dphi[rec])
    outputs = _corrected_outputs(system, wm_rec, xs[rec], kin.y, force[rec], q[rec], scheme.dt)
    return Response(
        t=kin.t[steps][rec],
        x_front=kin.x_front[steps][rec],
        outputs=outputs,
        wheel_forces=force[rec],
        min_tyre_force=min(fmin_app, float(force.min())),
        iterations=np.ones(steps.size - 1, dtype=int),
        converged=True,
    )


def _integrate_coupled(system: BridgeSystem, vehicle: Vehicle, wm: _WheelModes, speed: float,
                       fc: np.ndarray, x0: np.ndarray, v0: np.ndarray, scheme: Newmark):
    """States (x, v) of the coupled system at every step.

    Step-varying matrices while a wheel is on the bridge; from the step after which no wheel
    touches it again (the free vibration) the matrices are constant, bridge and vehicle are
    decoupled, and the rest is one linear recurrence (:func:`integrate_linear`, same
    trapezoidal rule, no loop over steps).
    """
    touching = np.any(wm.phi != 0.0, axis=(1, 2)) | np.any(wm.dphi != 0.0, axis=(1, 2))
    last = np.flatnonzero(touching)
    j = min(int(last[-1]) + 1 if last.size else 0, fc.shape[0] - 1)
    head = _WheelModes(wm.phi[: j + 1], wm.dphi[: j + 1])
    if kernels.enabled() and scheme.delta == 0.5 and scheme.beta == 0.25:
        # the same steps, each step's matrices formed as it is taken (none stored), or only
        # their diagonals and the wheels' terms (low rank)
        mc, om, zeta = _coupling(system, vehicle)
        steps = (kernels.coupled_newmark_low_rank if not system.first_release
                 else kernels.coupled_newmark)
        x, v, k_j, c_j = steps(
            mc, head.phi, head.dphi, vehicle.kt, vehicle.ct, vehicle.tyre_matrix(), om, zeta,
            vehicle.K, vehicle.C, speed, fc[: j + 1], x0, v0, scheme.a0, scheme.a1)
    else:
        mc, cc, kc = _coupled_matrices(system, vehicle, head, speed)
        x, v = integrate_time_varying(mc, cc, kc, fc[: j + 1], x0, v0, scheme,
                                      n_fixed=vehicle.n_dof)
        k_j, c_j = kc[j], cc[j]
    if j == fc.shape[0] - 1:
        return x, v
    x_free, v_free, _ = integrate_linear(mc, c_j, k_j, fc[j:], x[-1], v[-1], scheme)
    return np.concatenate([x, x_free[1:]]), np.concatenate([v, v_free[1:]])
