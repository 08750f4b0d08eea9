"""The numba-compiled low-rank coupled Newmark steps behind
:mod:`campaign.physics.compiled.kernels` (imported only when used): the truck coupled to the
modal bridge of a continuous or skew deck, each step's modal Schur complement solved by the
Woodbury identity for the wheels on the deck, the modal blocks never formed.

As in :mod:`campaign.physics.compiled.step_loops`, every loop runs in float64 with no fast-math
flags, every sum in a fixed order; compiled code is cached on disk.
"""

from __future__ import annotations

import numba
import numpy as np

from campaign.physics.compiled.envelope_loops import jit
from campaign.physics.compiled.step_loops import (
    _coupled_step,
    _first_states,
    _solve_in_place,
    _touches,
    _vehicle_block,
)


@numba.njit(cache=True, nogil=True, inline="always")
def _dot(a: np.ndarray, b: np.ndarray) -> float:
    """a . b (n,) in four partial sums over the indices modulo 4, added in a fixed order (four
    independent sums keep the adder busy; the order, and so the result, is the same on every
    machine)."""
    n = a.shape[0]
    s0 = s1 = s2 = s3 = 0.0
    for j in range(0, n - 3, 4):
        s0 += a[j] * b[j]
        s1 += a[j + 1] * b[j + 1]
        s2 += a[j + 2] * b[j + 2]
        s3 += a[j + 3] * b[j + 3]
    for j in range(n - n % 4, n):
        s0 += a[j] * b[j]
    return (s0 + s1) + (s2 + s3)


@jit
def _wheel_terms(phi: np.ndarray, dphi: np.ndarray, kt: np.ndarray, ct: np.ndarray,
                 e: np.ndarray, speed: float, a1: float, on0: np.ndarray, on1: np.ndarray,
                 i: int, xm: np.ndarray, vm: np.ndarray, xv: np.ndarray, vv: np.ndarray,
                 rhs_m: np.ndarray, rhs_v: np.ndarray) -> None:
    """The wheels' terms of step i's right-hand sides ``rhs_m``, ``rhs_v``: those of the modal
    blocks of a1 C_1 - K_0 and C_1 - C_0 off their diagonal (rank one per wheel on the bridge)
    and of the tyres' coupling, from the states xm, vm (modes) and xv, vv (vehicle)."""
    n_w, n_m = phi.shape[1], phi.shape[2]
    n_v = xv.shape[0]
    p0, dp0, p1 = phi[i], dphi[i], phi[i + 1]
    for w in range(n_w):
        ex = ev = 0.0
        for d in range(n_v):
            ex += e[w, d] * xv[d]
            ev += e[w, d] * vv[d]
        if on1[w]:
            px, pv = _dot(p1[w], xm), _dot(p1[w], vm)
            cm = ct[w] * (a1 * (px - ex) + (pv - ev))
            for r in range(n_m):
                rhs_m[r] += p1[w, r] * cm
            cv = -ct[w] * (a1 * px + pv)
            for d in range(n_v):
                rhs_v[d] += e[w, d] * cv
        if on0[w]:
            qx = kt[w] * _dot(p0[w], xm) + speed * ct[w] * _dot(dp0[w], xm)
            qv = ct[w] * _dot(p0[w], vm)
            cm = kt[w] * ex + ct[w] * ev - qx - qv
            for r in range(n_m):
                rhs_m[r] += p0[w, r] * cm
            for d in range(n_v):
                rhs_v[d] += e[w, d] * (qx + qv)


@jit
def _low_rank_solve(inv_diag: np.ndarray, p: np.ndarray, q: np.ndarray, mix: np.ndarray,
                    k: int, rhs: np.ndarray, x: np.ndarray, work: tuple) -> None:
    """x = (diag + P mix Q^T)^-1 rhs with P, Q (n_m, k) given by the first k rows of ``p``,
    ``q`` (n_w, n_m), ``mix`` (k, k) the top left of a (n_w, n_w) and ``inv_diag`` = 1 / diag:
    z = mix Q^T x solves (I + mix Q^T diag^-1 P) z = mix Q^T diag^-1 rhs, then
    x = diag^-1 (rhs - P z). ``work`` holds y (n_m, n_w), qy and small (n_w, n_w), qu and z
    (n_w,): scratch."""
    y, qy, small, qu, z = work
    n_m = inv_diag.shape[0]
    for r in range(n_m):
        x[r] = rhs[r] * inv_diag[r]
        for a in range(k):
            y[r, a] = p[a, r] * inv_diag[r]  # diag^-1 P
    for a in range(k):
        qu[a] = _dot(q[a], x)  # Q^T diag^-1 rhs
        for b in range(k):
            qy[a, b] = 0.0
        for r in range(n_m):  # Q^T diag^-1 P, a row at a time
            qa = q[a, r]
            for b in range(k):
                qy[a, b] += qa * y[r, b]
    for a in range(k):  # small = I + mix Q^T diag^-1 P, z = mix Q^T diag^-1 rhs
        z[a] = 0.0
        for b in range(k):
            small[a, b] = 1.0 if a == b else 0.0
        for c in range(k):
            m = mix[a, c]
            z[a] += m * qu[c]
            for b in range(k):
                small[a, b] += m * qy[c, b]
    _solve_in_place(small[:k, :k], z[:k])
    for r in range(n_m):
        acc = x[r]
        for a in range(k):
            acc -= y[r, a] * z[a]
        x[r] = acc


@jit
def _wheels_on(p1: np.ndarray, dp1: np.ndarray, on1: np.ndarray, g: np.ndarray,
               ct: np.ndarray, e: np.ndarray, speed: float, h_ww: np.ndarray, y: np.ndarray,
               rhs_m: np.ndarray, wheel: np.ndarray, p: np.ndarray, q: np.ndarray,
               mix: np.ndarray) -> int:
    """The k wheels on the bridge at the new step (``on1``) in the Schur complement
    diag + P (I - G H) Q^T: their indices (``wheel``), P's and Q's columns phi_w and
    h_w = g_w phi_w + speed ct_w dphi_w (rows of ``p``, ``q``), I - G H (``mix``), and the
    eliminated vehicle's term g_w phi_w (e_w . y) of the modal right-hand side ``rhs_m``
    (y = D^-1 r_v). Returns k."""
    n_w, n_m = p1.shape
    k = 0
    for w in range(n_w):
        if on1[w]:
            wheel[k] = w
            ey = 0.0
            for d in range(e.shape[1]):
                ey += e[w, d] * y[d]
            for r in range(n_m):
                p[k, r] = p1[w, r]
                q[k, r] = g[w] * p1[w, r] + speed * ct[w] * dp1[w, r]
                rhs_m[r] += g[w] * p1[w, r] * ey
            k += 1
    for a in range(k):
        for b in range(k):
            mix[a, b] = (1.0 if a == b else 0.0) - g[wheel[a]] * h_ww[wheel[a], wheel[b]]
    return k


@jit
def coupled_newmark_low_rank(m: np.ndarray, phi: np.ndarray, dphi: np.ndarray, kt: np.ndarray,
                             ct: np.ndarray, e: np.ndarray, omega: np.ndarray,
                             zeta: np.ndarray, k_v: np.ndarray, c_v: np.ndarray, speed: float,
                             f: np.ndarray, x0: np.ndarray, v0: np.ndarray, a0: float,
                             a1: float
                             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The steps of :func:`coupled_newmark` (same arguments and results, to round-off), the
    modal blocks never formed: with the k wheels on the bridge, the Schur complement is
    S = diag + P (I - G H) Q^T, P = [phi_w], Q = [h_w] (n_m, k), G = diag(g_w), H the
    e_w^T D^-1 e_w' of those wheels, and the right-hand side's modal blocks act as rank-one
    terms per wheel. Each step costs O(n_m k^2 + k^3) instead of the O(n_m^3) elimination.
    """
    n_s, n = f.shape
    n_w, n_m = phi.shape[1], phi.shape[2]
    n_v = n - n_m
    x, v = _first_states(n_s, x0, v0)
    m_v, p_v, d_inv, d_e, h_ww = _vehicle_block(m, k_v, c_v, e, n_m, a0, a1)
    g = kt + a1 * ct
    inv_diag = 1.0 / (omega * omega + a1 * (2.0 * zeta * omega) + a0)  # of S
    rest = a1 * (2.0 * zeta * omega) - omega * omega + a0  # of a1 C_1 - K_0 + a0 I
    on0, on1 = np.empty(n_w, dtype=np.bool_), np.empty(n_w, dtype=np.bool_)
    for w in range(n_w):
        on0[w] = _touches(phi[0, w], dphi[0, w])
    rhs_m, rhs_v, y = np.empty(n_m), np.empty(n_v), np.empty(n_v)
    p, q = np.empty((n_w, n_m)), np.empty((n_w, n_m))
    mix = np.empty((n_w, n_w))
    work = (np.empty((n_m, n_w)), np.empty((n_w, n_w)), np.empty((n_w, n_w)), np.empty(n_w),
            np.empty(n_w))
    wheel = np.empty(n_w, dtype=np.int64)
    for i in range(n_s - 1):
        xm, xv, vm, vv = x[i, :n_m], x[i, n_m:], v[i, :n_m], v[i, n_m:]
        p1, dp1 = phi[i + 1], dphi[i + 1]
        for w in range(n_w):
            on1[w] = _touches(p1[w], dp1[w])
        for r in range(n_m):
            rhs_m[r] = f[i, r] + f[i + 1, r] + rest[r] * xm[r] + 2.0 * a1 * vm[r]
        for a in range(n_v):
            acc = f[i, n_m + a] + f[i + 1, n_m + a]
            for b in range(n_v):
                acc += p_v[a, b] * xv[b] + 2.0 * a1 * m_v[a, b] * vv[b]
            rhs_v[a] = acc
        _wheel_terms(phi, dphi, kt, ct, e, speed, a1, on0, on1, i, xm, vm, xv, vv, rhs_m,
                     rhs_v)
        for a in range(n_v):  # eliminate the vehicle: y = D^-1 rhs_v
            acc = 0.0
            for b in range(n_v):
                acc += d_inv[a, b] * rhs_v[b]
            y[a] = acc
        k = _wheels_on(p1, dp1, on1, g, ct, e, speed, h_ww, y, rhs_m, wheel, p, q, mix)
        x_new, v_new = x[i + 1], v[i + 1]
        _low_rank_solve(inv_diag, p, q, mix, k, rhs_m, x_new, work)
        for a in range(n_v):  # x_v = D^-1 (r_v - C x_m)
            x_new[n_m + a] = y[a]
        for b in range(k):
            hx = _dot(q[b], x_new[:n_m])
            for a in range(n_v):
                x_new[n_m + a] += d_e[a, wheel[b]] * hx
        for j in range(n):
            v_new[j] = a1 * (x_new[j] - x[i, j]) - v[i, j]
        on0, on1 = on1, on0
    k_last, c_last = np.empty((n, n)), np.empty((n, n))
    _coupled_step(phi[n_s - 1], dphi[n_s - 1], kt, ct, e, omega, zeta, k_v, c_v, speed,
                  k_last, c_last)
    return x, v, k_last, c_last
