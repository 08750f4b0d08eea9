"""Bending and twisting moments on every plane orientation, and Wood-Armer design moments.

Conventions (SI): moments per unit breadth in N m/m (any consistent unit works: every function
here is linear or positively homogeneous in the moments), sagging positive. ``theta`` (degrees)
is the angle between the normal ``n`` of a plane and the x axis, as in the study's Section 4.

The study's equations (10) and (11) are used verbatim::

    m_n  = m_x cos^2 t + m_y sin^2 t - 2 m_xy sin t cos t                      (10)
    m_nt = (m_x - m_y) sin t cos t + m_xy (cos^2 t - sin^2 t)                   (11)

or, in double-angle form with p = (m_x + m_y)/2, q = (m_x - m_y)/2, r = m_xy::

    m_n  = p + q cos 2t - r sin 2t,        m_nt = q sin 2t + r cos 2t.

Both have period 180 degrees in ``t`` (and ``m_nt(t + 90) = -m_nt(t)``), so 0..179 degrees
covers every plane of the study's 0..360 sweep.

A note on the sign of ``m_xy``: with the project's ``m_xy = -2 D_xy w_xy`` (the tensor component
m_12 for w downwards), the tensorial normal moment on the plane of normal (cos a, sin a) is
``m_x cos^2 a + m_y sin^2 a + 2 m_xy sin a cos a``. Equation (10) is therefore that moment at
``a = -theta``: the study's theta is measured from x towards -y. The set of planes swept is the
same, so the extremes over all theta, the principal moments and the Wood-Armer moments (which only
use |m_xy|) do not depend on this; only the angle at which an extreme is reported does, and with
this pairing the study's labels hold (a node with m_xy > 0 hogs on the 45 degree plane).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, DTypeLike

from campaign.physics.compiled import kernels

WOOD_ARMER_KEYS = ("mx_bottom", "my_bottom", "mx_top", "my_top")
SWEEP_BYTES = 1 << 19  # scratch budget of a sweep batch (bytes): a quarter of a core's L2 cache


def plane_angles(step_deg: int = 1) -> np.ndarray:
    """Plane orientations 0, step, ..., < 180 degrees: one period of m_n and m_nt.

    Parameters
    ----------
    step_deg : int
        Step (degrees); must divide 180 for the grid to be periodic.
    """
    if step_deg <= 0 or 180 % step_deg:
        raise ValueError(f"step_deg must be a positive divisor of 180, got {step_deg}")
    return np.arange(0, 180, step_deg, dtype=float)


def plane_moments(
    mx: ArrayLike, my: ArrayLike, mxy: ArrayLike, theta_deg: ArrayLike
) -> tuple[np.ndarray, np.ndarray]:
    """Bending m_n and twisting m_nt moments on planes of normal at ``theta_deg`` to x.

    The study's equations (10) and (11).

    Parameters
    ----------
    mx, my, mxy : array_like, broadcastable to a common shape S
        Moments on the x and y planes and the twisting moment (N m/m).
    theta_deg : array_like (n_theta,)
        Angles between the plane normal and the x axis (degrees).

    Returns
    -------
    mn, mnt : ndarray (n_theta, *S)
        Bending and twisting moments per unit breadth on each plane (N m/m).
    """
    mx, my, mxy = np.broadcast_arrays(*(np.asarray(m, dtype=float) for m in (mx, my, mxy)))
    t = np.radians(np.atleast_1d(np.asarray(theta_deg, dtype=float)))
    t = t.reshape(t.shape + (1,) * mx.ndim)
    c, s = np.cos(t), np.sin(t)
    mn = mx * c**2 + my * s**2 - 2.0 * mxy * s * c
    mnt = (mx - my) * s * c + mxy * (c**2 - s**2)
    return mn, mnt


def _plane_basis(theta_deg: np.ndarray, dtype: DTypeLike) -> np.ndarray:
    """(2 n_theta, 3) rows mapping (p, q, r) to m_n (first n_theta rows) and m_nt (the rest)."""
    t2 = 2.0 * np.radians(theta_deg)
    c2, s2 = np.cos(t2), np.sin(t2)
    one, zero = np.ones_like(t2), np.zeros_like(t2)
    mn_rows = np.stack([one, c2, -s2], axis=1)
    mnt_rows = np.stack([zero, s2, c2], axis=1)
    return np.concatenate([mn_rows, mnt_rows]).astype(dtype)


def _pqr_by_step(mx: np.ndarray, my: np.ndarray, mxy: np.ndarray, dtype: DTypeLike) -> np.ndarray:
    """(n_t, n_nodes, 3) stack of p = (mx+my)/2, q = (mx-my)/2, r = mxy, formed in float64."""
    pqr = np.stack([0.5 * (mx + my), 0.5 * (mx - my), mxy], axis=-1)
    return np.ascontiguousarray(pqr, dtype=dtype)


def _nodes_per_batch(n_nodes: int, n_rows: int, itemsize: int) -> int:
    """Equal batches of nodes whose scratch, maxima and minima fit in :data:`SWEEP_BYTES`."""
    n_batches = -(-3 * n_nodes * n_rows * itemsize // SWEEP_BYTES)
    return max(1, -(-n_nodes // max(1, n_batches)))


def _sweep(pqr: np.ndarray, basis_t: np.ndarray, chunk: int) -> tuple[np.ndarray, np.ndarray]:
    """Running max and min over time of ``pqr[t] @ basis_t``: (n_nodes, n_rows) each.

    The loop runs over time steps (each step one matrix product for a batch of nodes and every
    plane, then an elementwise max and min into the running envelopes), so the working set is
    one batch's envelopes and scratch, never a (nodes, planes, steps) block.
    """
    n_t, n_nodes, _ = pqr.shape
    n_rows = basis_t.shape[1]
    hi = np.empty((n_nodes, n_rows), dtype=pqr.dtype)
    lo = np.empty_like(hi)
    scratch = np.empty((min(chunk, n_nodes), n_rows), dtype=pqr.dtype)
    for start in range(0, n_nodes, chunk):
        block = slice(start, start + chunk)
        top, bottom, batch = hi[block], lo[block], pqr[:, block]
        values = scratch[: top.shape[0]]
        np.matmul(batch[0], basis_t, out=top)
        bottom[...] = top
        for step in batch[1:]:
            np.matmul(step, basis_t, out=values)
            np.maximum(top, values, out=top)
            np.minimum(bottom, values, out=bottom)
    return hi, lo


def _check_histories(*arrays: ArrayLike) -> tuple[np.ndarray, ...]:
    """Validate equal-shaped (n_t, n_nodes) float arrays with n_t >= 1."""
    out = tuple(np.asarray(a, dtype=float) for a in arrays)
    shape = out[0].shape
    if len(shape) != 2 or shape[0] < 1 or any(a.shape != shape for a in out):
        raise ValueError(
            f"expected equal (n_t >= 1, n_nodes) histories, got {[a.shape for a in out]}"
        )
    return out


def plane_envelopes(
    mx: ArrayLike,
    my: ArrayLike,
    mxy: ArrayLike,
    theta_deg: ArrayLike,
    chunk: int | None = None,
    dtype: DTypeLike = np.float32,
    *,
    finite: bool = False,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Max and min over time of m_n and m_nt on every plane at every node.

    At every time step the states (p, q, r) of a batch of ``chunk`` nodes are mapped to all
    planes by one product with a fixed basis of the double-angle form, and folded into running
    maxima and minima. The working set is a few (chunk, planes) arrays that stay in cache, which
    is what makes this fast: the sweep is memory-bound, not arithmetic-bound. Each value is the
    same three-term product whatever the batch, so ``chunk`` changes the speed, not the result
    (beyond the round-off bound below).
    Twisting envelopes of orientations theta + 90 are mirrored from those of theta
    (m_nt(theta + 90) = -m_nt(theta)), which halves the twisting sweep on the usual grids.

    Accuracy of ``dtype=np.float32`` (the default, about twice as fast as float64): each plane
    moment is formed from three rounded products and two additions, so its error is at most
    about ``5 * 2**-24 * (|p| + |q| + |r|)``, i.e. below 1e-6 of the moment magnitude (under
    0.1 N m/m for moments of 1e5 N m/m). Taking a max or min over time adds no further error.
    ``dtype=np.float64`` agrees with a direct evaluation of equations (10)-(11) to round-off.
    Where the compiled kernels run (:mod:`campaign.physics.compiled.kernels`) the sweep is one
    compiled
    loop per node in float64 whatever ``dtype`` and ``chunk`` say; on a grid of four equal
    quarters (the study's 1 degree) each orientation's m_n and m_nt also give those of the
    orientations 45, 90 and 135 degrees on
    (:func:`~campaign.physics.compiled.kernels.plane_sweep_quarters`).

    Parameters
    ----------
    mx, my, mxy : array_like (n_t, n_nodes)
        Moment histories (N m/m): one row per time step (or truck position), one column per node.
    theta_deg : array_like (n_theta,)
        Plane orientations (degrees), e.g. :func:`plane_angles`.
    chunk : int, optional
        Nodes processed per batch; by default as many as keep the batch's envelopes and scratch
        within :data:`SWEEP_BYTES`.
    dtype : numpy dtype
        Precision of the numpy sweep (float32 or float64); results are returned as float64.
    finite : bool
        The caller has checked that every history value is finite (the compiled sweeps then
        skip their own check).

    Returns
    -------
    mn_max, mn_min, mnt_max, mnt_min : ndarray (n_theta, n_nodes)
        Envelopes over time of the bending and twisting moments on each plane (N m/m).
    """
    mx, my, mxy = _check_histories(mx, my, mxy)
    theta = np.atleast_1d(np.asarray(theta_deg, dtype=float))
    if chunk is not None and chunk < 1:
        raise ValueError(f"chunk must be >= 1, got {chunk}")
    if kernels.enabled() and kernels.quarter_grid(theta):
        return kernels.plane_sweep_quarters(mx, my, mxy, theta, finite=finite)
    direct, mirror = _twist_mirror(theta)
    basis = _plane_basis(theta, np.float64)
    n_theta = theta.shape[0]
    basis = np.concatenate([basis[:n_theta], basis[n_theta:][direct]])
    n_nodes = mx.shape[1]
    if kernels.enabled():
        hi, lo = kernels.plane_sweep(mx, my, mxy, basis.T, finite=finite)
    else:
        basis = basis.astype(dtype)
        if chunk is None:
            chunk = _nodes_per_batch(n_nodes, basis.shape[0], basis.itemsize)
        pqr = _pqr_by_step(mx, my, mxy, dtype)
        hi, lo = _sweep(pqr, np.ascontiguousarray(basis.T), chunk)
    hi, lo = hi.T.astype(float), lo.T.astype(float)
    mnt_max = np.empty((n_theta, n_nodes))
    mnt_min = np.empty((n_theta, n_nodes))
    mnt_max[direct], mnt_min[direct] = hi[n_theta:], lo[n_theta:]
    # m_nt(theta + 90) = -m_nt(theta) at every instant: its envelope is the mirrored one.
    source = np.searchsorted(direct, mirror[:, 1])
    mnt_max[mirror[:, 0]], mnt_min[mirror[:, 0]] = -lo[n_theta:][source], -hi[n_theta:][source]
    return hi[:n_theta], lo[:n_theta], mnt_max, mnt_min


def _twist_mirror(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Which twisting envelopes to compute, and which to mirror from them.

    Returns ``direct`` (sorted indices of the orientations computed) and ``mirror`` (k, 2):
    pairs (i, j) with theta_i = theta_j + 90 (mod 180), j in ``direct``, whose envelope follows
    from m_nt(theta + 90) = -m_nt(theta). With the usual 1-degree grid this halves the
    twisting sweep; orientations without a partner are computed directly.
    """
    reduced = np.mod(theta, 180.0)
    partner = np.mod(reduced - 90.0, 180.0)
    match = np.isclose(partner[:, None], reduced[None, :], rtol=0.0, atol=1e-9)
    # theta_i in [90, 180) with a partner theta_j = theta_i - 90 in [0, 90) is mirrored
    mirrored = np.flatnonzero((reduced >= 90.0 - 1e-9) & match.any(axis=1))
    direct = np.setdiff1d(np.arange(theta.size), mirrored)
    return direct, np.stack([mirrored, match[mirrored].argmax(axis=1)], axis=1).astype(int)


def static_plane_envelopes(
    mx: ArrayLike,
    my: ArrayLike,
    mxy: ArrayLike,
    theta_deg: ArrayLike,
    chunk: int | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Envelopes of the 'static' m_n and m_nt: :func:`plane_envelopes` in float64.

    The static histories (one row per truck position) have the same layout as the dynamic ones.
    They are computed once per scenario and are the DAF denominators, so the sweep is kept in
    float64.

    Parameters
    ----------
    mx, my, mxy : array_like (n_positions, n_nodes)
        Static moment histories (N m/m).
    theta_deg : array_like (n_theta,)
        Plane orientations (degrees).
    chunk : int, optional
        Nodes processed per batch (default: see :func:`plane_envelopes`).

    Returns
    -------
    mn_max, mn_min, mnt_max, mnt_min : ndarray (n_theta, n_nodes)
        Envelopes (N m/m).
    """
    return plane_envelopes(mx, my, mxy, theta_deg, chunk=chunk, dtype=np.float64)


def principal_moments(
    mx: ArrayLike, my: ArrayLike, mxy: ArrayLike
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Principal bending moments and the plane of the larger one.

    m_{1,2} = (m_x + m_y)/2 +/- sqrt(((m_x - m_y)/2)^2 + m_xy^2); the twisting moment vanishes
    on both principal planes, and ``m_1 - m_2`` is twice the largest twisting moment.

    Parameters
    ----------
    mx, my, mxy : array_like, broadcastable
        Moments (N m/m).

    Returns
    -------
    m1, m2 : ndarray
        Larger and smaller principal moments (N m/m), ``m1 >= m2``.
    theta1_deg : ndarray
        Orientation in [0, 180) of the plane carrying ``m1``, in the angle convention of
        equation (10) (:func:`plane_moments` at ``theta1_deg`` returns ``m1``); ``m2`` acts at
        ``theta1_deg + 90``. Zero where the moment state is isotropic.
    """
    mx, my, mxy = (np.asarray(m, dtype=float) for m in (mx, my, mxy))
    p, q = 0.5 * (mx + my), 0.5 * (mx - my)
    radius = np.hypot(q, mxy)
    theta1 = np.mod(0.5 * np.degrees(np.arctan2(-mxy, q)), 180.0)
    return p + radius, p - radius, theta1


def _wood_armer_bottom(
    mx: np.ndarray, my: np.ndarray, mxy: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Sagging (bottom steel) Wood-Armer moments, each >= 0 (N m/m)."""
    a = np.abs(mxy)
    mx_star, my_star = mx + a, my + a
    x_neg, y_neg = mx_star < 0.0, my_star < 0.0
    # The divisions are only used where their branch holds, and there |m| > |m_xy| >= 0.
    safe_mx = np.where(x_neg, mx, 1.0)
    safe_my = np.where(y_neg, my, 1.0)
    my_star = np.where(x_neg, my + np.abs(mxy**2 / safe_mx), my_star)
    mx_star = np.where(y_neg, mx + np.abs(mxy**2 / safe_my), mx_star)
    # The final clip zeroes the reset component (negative by its branch condition) and any
    # recomputed value still negative (the state hogs on every plane: no bottom steel).
    return np.maximum(mx_star, 0.0), np.maximum(my_star, 0.0)


def wood_armer(mx: ArrayLike, my: ArrayLike, mxy: ArrayLike) -> dict[str, np.ndarray]:
    """Wood-Armer design moments for orthogonal reinforcement along x and y.

    Bottom (sagging): m_x* = m_x + |m_xy|, m_y* = m_y + |m_xy|; if m_x* < 0 then m_x* = 0 and
    m_y* = m_y + |m_xy^2 / m_x|; if m_y* < 0 then m_y* = 0 and m_x* = m_x + |m_xy^2 / m_y|; a
    value still negative after that (the moment state hogs on every plane) means no bottom steel
    (0). Top (hogging) is the same with signs reversed: top(m) = -bottom(-m).

    These satisfy the normal-moment yield criterion on every plane:
    ``mx_bottom cos^2 t + my_bottom sin^2 t >= m_n(t)`` and
    ``mx_top cos^2 t + my_top sin^2 t <= m_n(t)`` for all t.

    Parameters
    ----------
    mx, my, mxy : array_like, broadcastable
        Moments (N m/m), sagging positive.

    Returns
    -------
    dict of ndarray
        ``mx_bottom``, ``my_bottom`` (>= 0, sagging capacities required) and ``mx_top``,
        ``my_top`` (<= 0: hogging capacities required, signed like the moments), N m/m.
    """
    mx, my, mxy = np.broadcast_arrays(*(np.asarray(m, dtype=float) for m in (mx, my, mxy)))
    mx_b, my_b = _wood_armer_bottom(mx, my, mxy)
    mx_t, my_t = _wood_armer_bottom(-mx, -my, -mxy)
    # 0.0 - x rather than -x so that "no top steel" is +0.0, not -0.0.
    return {"mx_bottom": mx_b, "my_bottom": my_b, "mx_top": 0.0 - mx_t, "my_top": 0.0 - my_t}


def wood_armer_envelopes(mx: ArrayLike, my: ArrayLike, mxy: ArrayLike) -> dict[str, np.ndarray]:
    """Per-node envelopes over time of the Wood-Armer design moments.

    Each component is enveloped on its own (its governing instants may differ), which is the
    usual, conservative design envelope. The histories are processed a few time steps at a
    time (:data:`SWEEP_BYTES` / 4 per array) so that the temporaries stay in cache; the values
    are those of :func:`wood_armer` on the whole history.

    Parameters
    ----------
    mx, my, mxy : array_like (n_t, n_nodes)
        Moment histories (N m/m).

    Returns
    -------
    dict of ndarray (n_nodes,)
        ``mx_bottom``, ``my_bottom``: max over time (>= 0); ``mx_top``, ``my_top``: min over
        time (<= 0). N m/m.
    """
    mx, my, mxy = _check_histories(mx, my, mxy)
    if kernels.enabled():
        return kernels.wood_armer_sweep(mx, my, mxy)
    steps = max(1, SWEEP_BYTES // (4 * mx.itemsize * mx.shape[1]))
    envelope: dict[str, np.ndarray] = {}
    for start in range(0, mx.shape[0], steps):
        window = slice(start, start + steps)
        for key, value in wood_armer(mx[window], my[window], mxy[window]).items():
            bottom = key.endswith("bottom")
            part = value.max(axis=0) if bottom else value.min(axis=0)
            if key in envelope:
                (np.maximum if bottom else np.minimum)(envelope[key], part, out=envelope[key])
            else:
                envelope[key] = part
    return envelope
