"""Closed-form reference solutions for verifying the beam and plate models and the solvers.

Conventions (SI): x along the span from the first support (m), y across from one edge (m),
deflection w positive downwards (the load direction), sagging moments positive.

References
----------
- Simply supported Euler-Bernoulli beam: frequencies f_n = (n pi / L)^2 sqrt(EI / m) / (2 pi);
  point-load statics from any strength-of-materials text (e.g. Roark's Formulas, table 8.1).
- L. Frýba, *Vibration of Solids and Structures under Moving Loads*, 3rd ed., Thomas Telford,
  1999, ch. 1: constant force moving on a simply supported beam (modal series).
- S. Timoshenko, S. Woinowsky-Krieger, *Theory of Plates and Shells*, 2nd ed., McGraw-Hill,
  1959, ch. 5 (Navier solution) and 11 (orthotropic plates).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# ----------------------------------------------------------------------------------------------
# Beam statics and free vibration
# ----------------------------------------------------------------------------------------------


def beam_frequencies(n_modes: int, length: float, ei: float, mass_per_length: float) -> np.ndarray:
    """Natural frequencies of a simply supported Euler-Bernoulli beam.

    Parameters
    ----------
    n_modes : int
        Number of modes (n = 1 .. n_modes).
    length : float
        Span L (m).
    ei : float
        Flexural rigidity EI (N m^2).
    mass_per_length : float
        m (kg/m).

    Returns
    -------
    ndarray (n_modes,)
        f_n = (n pi / L)^2 sqrt(EI / m) / (2 pi) (Hz).
    """
    n = np.arange(1, n_modes + 1)
    return (n * np.pi / length) ** 2 * np.sqrt(ei / mass_per_length) / (2.0 * np.pi)


def beam_point_load_deflection(
    x: np.ndarray, a: float, P: float, L: float, EI: float
) -> np.ndarray:
    """Static deflection of a simply supported beam under a point load.

    Parameters
    ----------
    x : array_like
        Positions along the span, 0 <= x <= L (m).
    a : float
        Load position from the first support (m).
    P : float
        Downward load (N).
    L : float
        Span (m).
    EI : float
        Flexural rigidity (N m^2).

    Returns
    -------
    ndarray
        w(x) (m, downwards): P b x (L^2 - b^2 - x^2) / (6 L EI) for x <= a with b = L - a, and
        the mirror expression for x > a.
    """
    x = np.asarray(x, dtype=float)
    b = L - a
    left = P * b * x * (L**2 - b**2 - x**2) / (6.0 * L * EI)
    xr = L - x
    right = P * a * xr * (L**2 - a**2 - xr**2) / (6.0 * L * EI)
    return np.where(x <= a, left, right)


def beam_point_load_moment(x: np.ndarray, a: float, P: float, L: float) -> np.ndarray:
    """Bending moment (N m, sagging positive) of a simply supported beam under a point load.

    M(x) = P (L - a) x / L for x <= a and P a (L - x) / L for x > a; arguments as in
    :func:`beam_point_load_deflection`.
    """
    x = np.asarray(x, dtype=float)
    return np.where(x <= a, P * (L - a) * x / L, P * a * (L - x) / L)


def beam_point_load_midspan_moment(a: np.ndarray, P: float, L: float) -> np.ndarray:
    """Midspan moment (N m) of a simply supported beam under a point load P (N) at a (m).

    P min(a, L - a) / 2; P L / 4 when the load is at midspan.
    """
    a = np.asarray(a, dtype=float)
    return P * np.minimum(a, L - a) / 2.0


# ----------------------------------------------------------------------------------------------
# Frýba: constant force moving on a simply supported beam
# ----------------------------------------------------------------------------------------------


def _forced_modal_response(
    t: np.ndarray, force: float, omega: np.ndarray, Omega: np.ndarray, zeta: float
) -> tuple[np.ndarray, np.ndarray]:
    """Displacement and velocity of q'' + 2 zeta w q' + w^2 q = force sin(Omega t), at rest at 0.

    ``t`` broadcasts against the mode axis of ``omega`` and ``Omega``.
    """
    omega_d = omega * np.sqrt(1.0 - zeta**2)
    detuning = omega**2 - Omega**2
    denom = detuning**2 + (2.0 * zeta * omega * Omega) ** 2
    resonant = denom <= 1e-24 * omega**4  # undamped and Omega == omega exactly
    safe = np.where(resonant, 1.0, denom)
    amp_sin = force * detuning / safe
    amp_cos = -force * 2.0 * zeta * omega * Omega / safe
    c = -amp_cos
    d = (-amp_sin * Omega + zeta * omega * c) / omega_d
    decay = np.exp(-zeta * omega * t)
    cos_d, sin_d = np.cos(omega_d * t), np.sin(omega_d * t)
    q = amp_sin * np.sin(Omega * t) + amp_cos * np.cos(Omega * t) + decay * (c * cos_d + d * sin_d)
    qd = Omega * (amp_sin * np.cos(Omega * t) - amp_cos * np.sin(Omega * t)) + decay * (
        (omega_d * d - zeta * omega * c) * cos_d - (omega_d * c + zeta * omega * d) * sin_d
    )
    # exact resonance without damping: q = F (sin wt - wt cos wt) / (2 w^2)
    q_res = force * (np.sin(omega * t) - omega * t * np.cos(omega * t)) / (2.0 * omega**2)
    qd_res = force * t * np.sin(omega * t) / 2.0
    return np.where(resonant, q_res, q), np.where(resonant, qd_res, qd)


def _free_modal_response(
    tau: np.ndarray, q0: np.ndarray, qd0: np.ndarray, omega: np.ndarray, zeta: float
) -> np.ndarray:
    """Damped free vibration q(tau) from displacement q0 and velocity qd0 at tau = 0."""
    omega_d = omega * np.sqrt(1.0 - zeta**2)
    decay = np.exp(-zeta * omega * tau)
    return decay * (
        q0 * np.cos(omega_d * tau) + (qd0 + zeta * omega * q0) / omega_d * np.sin(omega_d * tau)
    )


def fryba_moving_force(
    x: np.ndarray,
    t: np.ndarray,
    P: float,
    v: float,
    L: float,
    EI: float,
    m: float,
    n_terms: int = 50,
    zeta: float = 0.0,
) -> np.ndarray:
    """Deflection of a simply supported beam crossed by a constant force (Frýba, ch. 1).

    The force P enters at x = 0 at t = 0 with the beam at rest and moves at constant speed v.
    Modal series w = sum_j q_j(t) sin(j pi x / L), with
    q_j'' + 2 zeta w_j q_j' + w_j^2 q_j = (2 P / (m L)) sin(j pi v t / L), including the
    free-vibration (transient) terms. For t > L / v (force gone) each mode continues in free
    vibration from its state at exit; for t < 0 the beam is at rest. Undamped, this is Frýba's
    w = w0 sum_j [sin(j w t) - (alpha / j) sin(w_j t)] / (j^2 (j^2 - alpha^2)), with
    w0 = 2 P L^3 / (pi^4 EI), w = pi v / L, alpha = w / w_1.

    Parameters
    ----------
    x : array_like
        Positions along the span (m).
    t : array_like
        Times (s); broadcast against ``x``.
    P : float
        Downward force (N).
    v : float
        Speed (m/s), > 0.
    L : float
        Span (m).
    EI : float
        Flexural rigidity (N m^2).
    m : float
        Mass per unit length (kg/m).
    n_terms : int
        Number of modes in the series (the static part converges as 1/j^4).
    zeta : float
        Modal damping ratio, the same for every mode (-), 0 <= zeta < 1.

    Returns
    -------
    ndarray
        w (m, downwards), of the broadcast shape of ``x`` and ``t``.
    """
    x, t = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(t, dtype=float))
    j = np.arange(1, n_terms + 1)
    omega = (j * np.pi / L) ** 2 * np.sqrt(EI / m)
    Omega = j * np.pi * v / L
    force = 2.0 * P / (m * L)
    t_exit = L / v
    t_on = np.clip(t, 0.0, t_exit)[..., None]
    q, qd = _forced_modal_response(t_on, force, omega, Omega, zeta)
    tau = np.clip(t - t_exit, 0.0, None)[..., None]
    q = np.where(tau > 0.0, _free_modal_response(tau, q, qd, omega, zeta), q)
    q = np.where((t < 0.0)[..., None], 0.0, q)
    return np.sum(q * np.sin(np.pi * j * x[..., None] / L), axis=-1)


def fryba_daf(
    P: float,
    v: float,
    L: float,
    EI: float,
    m: float,
    n_terms: int = 50,
    n_time: int = 4001,
    zeta: float = 0.0,
    after_exit: float = 0.0,
) -> float:
    """Dynamic amplification of midspan deflection for a constant force crossing the beam.

    DAF = max over time of w(L/2, t) / (P L^3 / (48 EI)), the static maximum. By default the
    maximum is taken over the crossing only (0 <= v t <= L), as in Frýba's definition of the
    dynamic coefficient; ``after_exit`` extends the window by that many crossing times of free
    vibration. Below about half the critical speed (alpha < 0.5) the maximum occurs while the
    force is on the beam and the two agree.

    Parameters
    ----------
    P, v, L, EI, m, n_terms, zeta
        As in :func:`fryba_moving_force`.
    n_time : int
        Number of time samples over the crossing (the window is sampled uniformly).
    after_exit : float
        Extra window after the force leaves, in units of the crossing time L / v (-).

    Returns
    -------
    float
        DAF (-).
    """
    t_exit = L / v
    n_samples = int(np.ceil(n_time * (1.0 + after_exit)))
    t = np.linspace(0.0, t_exit * (1.0 + after_exit), n_samples)
    w = fryba_moving_force(L / 2.0, t, P, v, L, EI, m, n_terms=n_terms, zeta=zeta)
    return float(np.max(w) / (P * L**3 / (48.0 * EI)))


# ----------------------------------------------------------------------------------------------
# Navier: orthotropic rectangular plate simply supported on all four edges
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class PlateResponse:
    """Deflection and moments of a plate at a set of points.

    Attributes
    ----------
    w : ndarray
        Deflection (m, downwards).
    mx, my : ndarray
        Bending moments per unit breadth (N m/m, sagging positive):
        m_x = -(Dx w_xx + D1 w_yy), m_y = -(D1 w_xx + Dy w_yy).
    mxy : ndarray
        Twisting moment per unit breadth m_xy = -2 Dxy w_xy (N m/m).
    """

    w: np.ndarray
    mx: np.ndarray
    my: np.ndarray
    mxy: np.ndarray


def isotropic_rigidities(d: float, nu: float) -> tuple[float, float, float, float]:
    """(Dx, Dy, D1, Dxy) of an isotropic plate of rigidity D = E h^3 / (12 (1 - nu^2)) (N m).

    Dx = Dy = D, D1 = nu D, Dxy = (1 - nu) D / 2, so that H = D1 + 2 Dxy = D.
    """
    return d, d, nu * d, (1.0 - nu) * d / 2.0


def _navier_response(
    x: np.ndarray,
    y: np.ndarray,
    load_coefficients: np.ndarray,
    a: float,
    b: float,
    rigidities: tuple[float, float, float, float],
) -> PlateResponse:
    """Sum the double sine series of a load with sine coefficients q_mn (N/m^2), (n_m, n_n)."""
    d_x, d_y, d_1, d_xy = rigidities
    x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    n_m, n_n = load_coefficients.shape
    am = np.arange(1, n_m + 1) * np.pi / a
    bn = np.arange(1, n_n + 1) * np.pi / b
    h = d_1 + 2.0 * d_xy
    stiffness = (
        d_x * am[:, None] ** 4
        + 2.0 * h * am[:, None] ** 2 * bn[None, :] ** 2
        + d_y * bn[None, :] ** 4
    )
    coef = load_coefficients / stiffness  # W_mn (m)
    sx, cx = np.sin(np.outer(x.ravel(), am)), np.cos(np.outer(x.ravel(), am))
    sy, cy = np.sin(np.outer(y.ravel(), bn)), np.cos(np.outer(y.ravel(), bn))

    def series(weights: np.ndarray, fx: np.ndarray, fy: np.ndarray) -> np.ndarray:
        return np.sum((fx @ (coef * weights)) * fy, axis=1).reshape(x.shape)

    w = series(np.ones_like(coef), sx, sy)
    w_xx = series(-(am[:, None] ** 2) * np.ones_like(coef), sx, sy)
    w_yy = series(-(bn[None, :] ** 2) * np.ones_like(coef), sx, sy)
    w_xy = series(am[:, None] * bn[None, :], cx, cy)
    return PlateResponse(
        w=w,
        mx=-(d_x * w_xx + d_1 * w_yy),
        my=-(d_1 * w_xx + d_y * w_yy),
        mxy=-2.0 * d_xy * w_xy,
    )


def navier_plate_point_load(
    x: np.ndarray,
    y: np.ndarray,
    xi: float,
    eta: float,
    P: float,
    a: float,
    b: float,
    d_x: float,
    d_y: float,
    d_1: float,
    d_xy: float,
    n_terms: int = 100,
) -> PlateResponse:
    """Orthotropic plate simply supported on all four edges under a point load (Navier).

    Plate equation Dx w_xxxx + 2 H w_xxyy + Dy w_yyyy = q with H = D1 + 2 Dxy;
    w = sum_mn W_mn sin(m pi x / a) sin(n pi y / b) for m, n = 1 .. n_terms, with
    q_mn = 4 P sin(m pi xi / a) sin(n pi eta / b) / (a b). The deflection series converges
    everywhere; the moment series converges away from the load point (the moments are
    logarithmically singular under it).

    Parameters
    ----------
    x, y : array_like
        Evaluation points (m), 0 <= x <= a, 0 <= y <= b; broadcast together.
    xi, eta : float
        Load position (m).
    P : float
        Downward point load (N).
    a, b : float
        Plate dimensions along x and y (m).
    d_x, d_y : float
        Flexural rigidities along x and y (N m).
    d_1 : float
        Coupling (Poisson) rigidity D1 (N m), nu D for an isotropic plate.
    d_xy : float
        Torsional rigidity Dxy (N m), (1 - nu) D / 2 for an isotropic plate.
    n_terms : int
        Number of terms in each direction.

    Returns
    -------
    PlateResponse
        w (m), m_x, m_y, m_xy (N m/m) at the points.
    """
    m = np.arange(1, n_terms + 1)
    q_mn = (4.0 * P / (a * b)) * np.outer(np.sin(m * np.pi * xi / a), np.sin(m * np.pi * eta / b))
    return _navier_response(x, y, q_mn, a, b, (d_x, d_y, d_1, d_xy))


def navier_plate_udl(
    x: np.ndarray,
    y: np.ndarray,
    q: float,
    a: float,
    b: float,
    d_x: float,
    d_y: float,
    d_1: float,
    d_xy: float,
    n_terms: int = 51,
) -> PlateResponse:
    """Orthotropic plate simply supported on all four edges under a uniform load q (Navier).

    As :func:`navier_plate_point_load` with q_mn = 16 q / (pi^2 m n) for odd m and n and 0
    otherwise (m, n = 1 .. n_terms).

    Parameters
    ----------
    x, y : array_like
        Evaluation points (m); broadcast together.
    q : float
        Downward pressure (N/m^2).
    a, b, d_x, d_y, d_1, d_xy, n_terms
        As in :func:`navier_plate_point_load`.

    Returns
    -------
    PlateResponse
        w (m), m_x, m_y, m_xy (N m/m) at the points.
    """
    m = np.arange(1, n_terms + 1)
    odd = np.where(m % 2 == 1, 1.0 / m, 0.0)
    q_mn = (16.0 * q / np.pi**2) * np.outer(odd, odd)
    return _navier_response(x, y, q_mn, a, b, (d_x, d_y, d_1, d_xy))
