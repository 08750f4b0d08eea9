"""Compiled kernels for the hot loops of a crossing; the numpy code is the reference.

- :func:`plane_sweep` (any orientations) and :func:`plane_sweep_quarters` (a grid of four
  equal quarters, such as the study's 1 degree): envelopes over time of every plane's m_n and
  m_nt at every node;
- :func:`wood_armer_sweep`: envelopes over time of the Wood-Armer design moments;
- :func:`coupled_matrices` and :func:`newmark_time_varying`: the step-varying damping and
  stiffness of the truck on the modal bridge, and the Newmark steps through them
  (:func:`coupled_newmark` does both, forming each step's matrices as it needs them;
  :func:`coupled_newmark_low_rank` takes the same steps through the matrices' diagonals and
  the wheels' low-rank terms);
- :func:`linear_recurrence`: the states of a constant linear system (approach, free
  vibration), step after step;
- :func:`line_values_at`: the mode shapes (and slopes) under every wheel at every step.

Each does in numba (:mod:`campaign.physics.compiled.envelope_loops` and
:mod:`campaign.physics.compiled.step_loops`), one node or one step at a time and in
float64, what the numpy reference does in whole-array operations
(:func:`campaign.physics.moments.planes.plane_envelopes`,
:func:`campaign.physics.moments.planes.wood_armer`,
:func:`campaign.physics.solvers.newmark.integrate_time_varying`,
:meth:`campaign.physics.bridges.influence.LineInfluence.at`); the tests hold them to it. They run
when numba imports and the environment variable ``CAMPAIGN_KERNELS`` is not ``numpy``. Both
give the same results to round-off (the numpy plane sweep is float32 by default: see
:func:`~campaign.physics.moments.planes.plane_envelopes`); a campaign's jobs all use the kernels of
the machine they run on, so results are identical across runs and ``--jobs`` values.
"""

from __future__ import annotations

import functools
import importlib
import os
from types import ModuleType

import numpy as np

KERNELS_ENV = "CAMPAIGN_KERNELS"
"""Environment variable: ``numpy`` forces the numpy reference code."""

ANGLE_LANES = 16
"""The quarter sweep's orientations are padded to a multiple of this (two AVX-512 or four AVX2
vectors of float64), so its loop over them has no scalar remainder; each orientation's values
are the same operations either way."""


@functools.cache
def _compiled(module: str = "envelope_loops") -> ModuleType | None:
    """:mod:`campaign.physics.compiled.envelope_loops` (or ``step_loops``, ``low_rank_steps``),
    or None where numba does not import."""
    try:
        return importlib.import_module(f"campaign.physics.compiled.{module}")
    except ImportError:  # pragma: no cover - numba is a dependency on the usual platforms
        return None


def _steps() -> ModuleType | None:
    """:mod:`campaign.physics.compiled.step_loops`: the time-stepping loops (None where numba does
    not import; callers run only when :func:`enabled`)."""
    return _compiled("step_loops")


def enabled() -> bool:
    """Whether the compiled kernels run (numba imports and ``CAMPAIGN_KERNELS != numpy``)."""
    return os.environ.get(KERNELS_ENV, "").strip().lower() != "numpy" and _compiled() is not None


def name() -> str:
    """'compiled' or 'numpy': the kernels a crossing runs with now."""
    return "compiled" if enabled() else "numpy"


def _by_node(*histories: np.ndarray) -> tuple[np.ndarray, ...]:
    """(n_t, n_nodes) histories as contiguous float64 (n_nodes, n_t) rows."""
    return tuple(np.ascontiguousarray(np.asarray(h, dtype=float).T) for h in histories)


def plane_sweep(mx: np.ndarray, my: np.ndarray, mxy: np.ndarray, basis: np.ndarray, *,
                finite: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Max and min over time of ``(p, q, r)(t) @ basis`` at every node (float64), with
    p = (m_x + m_y)/2, q = (m_x - m_y)/2, r = m_xy.

    Parameters
    ----------
    mx, my, mxy : ndarray (n_t, n_nodes)
        Moment histories (any moment unit; the envelopes are in the same).
    basis : ndarray (3, n_rows)
        Each column maps (p, q, r) to one plane moment.
    finite : bool
        The caller has checked that every history value is finite.

    Returns
    -------
    hi, lo : ndarray (n_nodes, n_rows)
    """
    rows = _by_node(mx, my, mxy)
    if not finite:  # the sweeps' max and min assume no NaN
        _check_finite(rows)
    return _compiled().plane_sweep(*rows, np.ascontiguousarray(basis, dtype=float))


def plane_sweep_quarters(mx: np.ndarray, my: np.ndarray, mxy: np.ndarray,
                         theta_deg: np.ndarray, *, finite: bool = False) -> tuple[np.ndarray, ...]:
    """Envelopes over time of m_n and m_nt on a grid of ``4 n_q`` orientations that splits
    into four equal quarters (0 <= t < 45, then t + 45, t + 90, t + 135 degrees).

    With u = q cos 2t - r sin 2t and w = q sin 2t + r cos 2t at t of the first quarter, the
    double-angle form gives every plane from two products: m_n(t) = p + u, m_n(t + 45) = p - w,
    m_n(t + 90) = p - u, m_n(t + 135) = p + w, m_nt(t) = w, m_nt(t + 45) = u, m_nt(t + 90) = -w,
    m_nt(t + 135) = -u. That is a third of the arithmetic of the general sweep.

    Parameters
    ----------
    mx, my, mxy : ndarray (n_t, n_nodes)
        Moment histories.
    theta_deg : ndarray (4 n_q,)
        The orientations (degrees), e.g. ``plane_angles(1)``; see :func:`quarter_grid`.
    finite : bool
        The caller has checked that every history value is finite.

    Returns
    -------
    mn_max, mn_min, mnt_max, mnt_min : ndarray (4 n_q, n_nodes)
    """
    n_q = theta_deg.size // 4
    t2 = 2.0 * np.radians(np.asarray(theta_deg[:n_q], dtype=float))
    rows = _by_node(mx, my, mxy)
    if not finite:  # the sweeps' max and min assume no NaN
        _check_finite(rows)
    # the loop over orientations runs in whole vectors: padded with copies of the last one
    t2 = np.concatenate([t2, np.full(-n_q % ANGLE_LANES, t2[-1])])
    env = _compiled().quarter_plane_sweep(*rows, np.cos(t2), np.sin(t2))[:, :, :n_q]
    hi, lo = env[:, 0::2], env[:, 1::2]  # quantities p+u, p-u, p-w, p+w, u, w
    mn_max = np.concatenate([hi[:, 0], hi[:, 2], hi[:, 1], hi[:, 3]], axis=1).T
    mn_min = np.concatenate([lo[:, 0], lo[:, 2], lo[:, 1], lo[:, 3]], axis=1).T
    mnt_max = np.concatenate([hi[:, 5], hi[:, 4], -lo[:, 5], -lo[:, 4]], axis=1).T
    mnt_min = np.concatenate([lo[:, 5], lo[:, 4], -hi[:, 5], -hi[:, 4]], axis=1).T
    return mn_max, mn_min, mnt_max, mnt_min


def quarter_grid(theta_deg: np.ndarray) -> bool:
    """Whether ``theta_deg`` is 0, d, 2d, ... < 180 degrees with 45 / d whole (4 equal quarters)."""
    n = theta_deg.size
    return n > 0 and n % 4 == 0 and np.array_equal(theta_deg, np.arange(n) * (180.0 / n))


def _check_finite(rows: tuple[np.ndarray, ...]) -> None:
    """The sweeps' max and min assume no NaN: refuse non-finite histories."""
    if not all(np.isfinite(r).all() for r in rows):
        raise ValueError("moment histories must be finite")


def wood_armer_sweep(mx: np.ndarray, my: np.ndarray, mxy: np.ndarray) -> dict[str, np.ndarray]:
    """Per-node envelopes over time of the Wood-Armer moments: the keys and values of
    :func:`campaign.physics.moments.planes.wood_armer_envelopes` (units of the input)."""
    out = _compiled().wood_armer_sweep(*_by_node(mx, my, mxy))
    return dict(zip(("mx_bottom", "my_bottom", "mx_top", "my_top"), out, strict=True))


def newmark_time_varying(m: np.ndarray, c: np.ndarray, k: np.ndarray, f: np.ndarray,
                         x0: np.ndarray, v0: np.ndarray, a0: float,
                         a1: float) -> tuple[np.ndarray, np.ndarray]:
    """Newmark (trapezoidal rule) with step-varying C, K: one LU solve of K*_{n+1} per step.

    The recurrence of :func:`campaign.physics.solvers.newmark.integrate_time_varying`:
    K*_{n+1} x_{n+1} = (a0 M + a1 C_{n+1} - K_n) x_n + (2 a1 M + C_{n+1} - C_n) v_n
    + F_n + F_{n+1}, then v_{n+1} = a1 (x_{n+1} - x_n) - v_n. Shapes as there.
    """
    arrays = (np.ascontiguousarray(a, dtype=float) for a in (m, c, k, f, x0, v0))
    return _steps().newmark_time_varying(*arrays, float(a0), float(a1))


def coupled_matrices(phi: np.ndarray, dphi: np.ndarray, kt: np.ndarray, ct: np.ndarray,
                     e: np.ndarray, omega: np.ndarray, zeta: np.ndarray, k_v: np.ndarray,
                     c_v: np.ndarray, speed: float) -> tuple[np.ndarray, np.ndarray]:
    """Stiffness and damping (n_s, n, n), n = n_m + n_v, of a modal bridge and a vehicle
    coupled through its tyres: the matrices of
    :func:`campaign.physics.solvers.modal_solver._coupled_matrices`, built step by step.

    Parameters
    ----------
    phi, dphi : ndarray (n_s, n_w, n_m)
        Mode shapes and their x-slopes (1/m) under every wheel at every step.
    kt, ct : ndarray (n_w,)
        Tyre stiffness (N/m) and damping (N s/m).
    e : ndarray (n_w, n_v)
        Tyre matrix: 1 at each wheel's vertical DOF (a zero row for a moving force).
    omega, zeta : ndarray (n_m,)
        Circular frequencies (rad/s) and damping ratios of the modes.
    k_v, c_v : ndarray (n_v, n_v)
        Vehicle stiffness and damping.
    speed : float
        Vehicle speed (m/s).
    """
    arrays = (np.ascontiguousarray(a, dtype=float)
              for a in (phi, dphi, kt, ct, e, omega, zeta, k_v, c_v))
    return _steps().coupled_matrices(*arrays, float(speed))


def coupled_newmark(m: np.ndarray, phi: np.ndarray, dphi: np.ndarray, kt: np.ndarray,
                    ct: np.ndarray, e: np.ndarray, omega: np.ndarray, zeta: np.ndarray,
                    k_v: np.ndarray, c_v: np.ndarray, speed: float, f: np.ndarray,
                    x0: np.ndarray, v0: np.ndarray, a0: float, a1: float
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`newmark_time_varying` through the matrices of :func:`coupled_matrices` (same
    arguments as the two), each step's matrices formed as the step needs them, so the
    (n_s, n, n) stiffness and damping are never stored: the same x, v to round-off.

    The vehicle's DOFs are eliminated by blocks. With the modes first,
    K* = [[A, B], [C, D]], where D = K_v + a0 M_v + a1 C_v is the same at every step and
    B = -sum_w g_w phi_w e_w^T, C = -sum_w e_w h_w^T run over the wheels on the bridge
    (g_w = kt_w + a1 ct_w, h_w = g_w phi_w + speed ct_w dphi_w). D is inverted once; each
    step solves the (n_m, n_m) Schur complement
    A - B D^-1 C = A - sum_{w, w'} g_w phi_w (e_w^T D^-1 e_w') h_w'^T for the modes, then
    x_v = D^-1 (r_v - C x_m): about half the arithmetic of eliminating the whole
    (n_m + n_v) K*. ``m`` must be the identity on the modes (as the modal bridge's is).

    Returns
    -------
    x, v : ndarray (n_s, n)
        Displacements and velocities at every step.
    k_last, c_last : ndarray (n, n)
        Stiffness and damping of the last step (those of the free vibration that follows).
    """
    _check_modal_mass(m, omega.shape[0])
    arrays = (np.ascontiguousarray(a, dtype=float)
              for a in (m, phi, dphi, kt, ct, e, omega, zeta, k_v, c_v))
    vectors = (np.ascontiguousarray(a, dtype=float) for a in (f, x0, v0))
    return _steps().coupled_newmark(*arrays, float(speed), *vectors, float(a0), float(a1))


def coupled_newmark_low_rank(m: np.ndarray, phi: np.ndarray, dphi: np.ndarray, kt: np.ndarray,
                             ct: np.ndarray, e: np.ndarray, omega: np.ndarray,
                             zeta: np.ndarray, k_v: np.ndarray, c_v: np.ndarray, speed: float,
                             f: np.ndarray, x0: np.ndarray, v0: np.ndarray, a0: float,
                             a1: float
                             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`coupled_newmark` (same arguments and results, to round-off) without forming the
    modal blocks: each step's work grows with n_m k^2, not n_m^3 (k wheels on the bridge).

    The modal blocks are diagonal plus one rank-one term per wheel on the bridge,
    A = diag(w^2 + a1 2 zeta w + a0) + sum_w phi_w h_w^T, so the Schur complement is
    S = A - B D^-1 C = diag + P (I - G H) Q^T with P = [phi_w], Q = [h_w] (n_m, k),
    G = diag(g_w) and H_ww' = e_w^T D^-1 e_w' over the wheels on the bridge. With
    z = (I - G H) Q^T x, S x = r is the k x k system (I + (I - G H) Q^T diag^-1 P) z =
    (I - G H) Q^T diag^-1 r, then x = diag^-1 (r - P z) (the Woodbury identity). The
    right-hand side's modal blocks a1 C_1 - K_0 and C_1 - C_0 act the same way: diagonal
    terms, then one rank-one term per wheel. ``m`` must be the identity on the modes.
    """
    _check_modal_mass(m, omega.shape[0])
    arrays = (np.ascontiguousarray(a, dtype=float)
              for a in (m, phi, dphi, kt, ct, e, omega, zeta, k_v, c_v))
    vectors = (np.ascontiguousarray(a, dtype=float) for a in (f, x0, v0))
    steps = _compiled("low_rank_steps")
    return steps.coupled_newmark_low_rank(*arrays, float(speed), *vectors, float(a0), float(a1))


def _check_modal_mass(m: np.ndarray, n_m: int) -> None:
    """Refuse a coupled mass that is not the identity on the modes (uncoupled from the vehicle)."""
    if not (np.array_equal(m[:n_m, :n_m], np.eye(n_m)) and not m[:n_m, n_m:].any()
            and not m[n_m:, :n_m].any()):
        raise ValueError("coupled_newmark needs a mass matrix that is the identity on the modes")


def linear_recurrence(transition: np.ndarray, x0: np.ndarray, g: np.ndarray) -> np.ndarray:
    """All states of x_{n+1} = T x_n + g_n, step after step: the compiled form of
    :func:`campaign.physics.solvers.newmark.linear_scan` (same arguments and result, to round-off).

    The scan forms them in ceil(log2 n) whole-array products, about m log2(n) times the
    arithmetic of the plain recurrence; compiled, the recurrence is the cheaper one.
    """
    arrays = (np.ascontiguousarray(a, dtype=float) for a in (np.transpose(transition), x0, g))
    return _steps().linear_recurrence(*arrays)


def line_values_at(values: np.ndarray, edges: np.ndarray, x: np.ndarray, line: np.ndarray,
                   dx: int = 0) -> np.ndarray:
    """:meth:`campaign.physics.bridges.influence.LineInfluence.at` in one compiled loop over the
    loads
    (no (n_t, n_w, 4, n_out) gather): ``values`` (n_out, n_lines, n_el, 4) at loads ``x``
    (n_t, n_w) (m) on lines ``line`` (n_w,), or their x-derivative (per m) for ``dx=1``."""
    arrays = (np.ascontiguousarray(a, dtype=float) for a in (values, edges, x))
    return _compiled().line_values_at(*arrays, np.ascontiguousarray(line, dtype=np.int64),
                                      int(dx))
