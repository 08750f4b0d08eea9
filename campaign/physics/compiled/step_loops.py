"""The numba-compiled time-stepping loops behind :mod:`campaign.physics.compiled.kernels` (imported
only when used): the Newmark steps with step-varying matrices, the truck coupled to the modal
bridge (its DOFs eliminated by blocks), and constant linear recurrences.

Each loop runs one step at a time in float64, with no fast-math flags: every sum keeps its
order, so results are the same on every machine. Compiled code is cached on disk.
"""

from __future__ import annotations

import numpy as np

from campaign.physics.compiled.envelope_loops import jit


@jit
def _solve_in_place(a: np.ndarray, b: np.ndarray) -> None:
    """b <- a^-1 b by Gaussian elimination with partial pivoting; a is overwritten."""
    n = b.shape[0]
    for col in range(n):
        pivot = col
        for row in range(col + 1, n):
            if abs(a[row, col]) > abs(a[pivot, col]):
                pivot = row
        if pivot != col:
            for j in range(col, n):
                a[col, j], a[pivot, j] = a[pivot, j], a[col, j]
            b[col], b[pivot] = b[pivot], b[col]
        inv = 1.0 / a[col, col]
        for row in range(col + 1, n):
            factor = a[row, col] * inv
            if factor != 0.0:
                for j in range(col + 1, n):
                    a[row, j] -= factor * a[col, j]
                b[row] -= factor * b[col]
    for row in range(n - 1, -1, -1):
        acc = b[row]
        for j in range(row + 1, n):
            acc -= a[row, j] * b[j]
        b[row] = acc / a[row, row]


@jit
def _newmark_step(m: np.ndarray, c1: np.ndarray, c0: np.ndarray, k1: np.ndarray,
                  k0: np.ndarray, f0: np.ndarray, f1: np.ndarray, xi: np.ndarray,
                  vi: np.ndarray, a0: float, a1: float, keff: np.ndarray, rhs: np.ndarray,
                  x_new: np.ndarray, v_new: np.ndarray) -> None:
    """One step of :func:`newmark_time_varying`: x_new, v_new from xi, vi (``keff``, ``rhs``
    are scratch)."""
    n = m.shape[0]
    for row in range(n):
        acc = f0[row] + f1[row]
        for j in range(n):
            a0m = a0 * m[row, j]
            a1c = a1 * c1[row, j]
            keff[row, j] = k1[row, j] + a0m + a1c
            acc += ((a0m + a1c - k0[row, j]) * xi[j]
                    + (2.0 * a1 * m[row, j] + c1[row, j] - c0[row, j]) * vi[j])
        rhs[row] = acc
    _solve_in_place(keff, rhs)
    for j in range(n):
        x_new[j] = rhs[j]
        v_new[j] = a1 * (rhs[j] - xi[j]) - vi[j]


@jit
def newmark_time_varying(m: np.ndarray, c: np.ndarray, k: np.ndarray, f: np.ndarray,
                         x0: np.ndarray, v0: np.ndarray, a0: float,
                         a1: float) -> tuple[np.ndarray, np.ndarray]:
    """x, v (n_s, n): one pivoted elimination of K*_{n+1} per step (``kernels`` has the maths)."""
    n_s, n = f.shape
    x = np.empty((n_s, n))
    v = np.empty((n_s, n))
    x[0], v[0] = x0, v0
    keff = np.empty((n, n))
    rhs = np.empty(n)
    for i in range(n_s - 1):
        _newmark_step(m, c[i + 1], c[i], k[i + 1], k[i], f[i], f[i + 1], x[i], v[i], a0, a1,
                      keff, rhs, x[i + 1], v[i + 1])
    return x, v


@jit
def _touches(phi: np.ndarray, dphi: np.ndarray) -> bool:
    """Whether a wheel's mode shapes or slopes (n_m,) are not all zero (it is on the bridge)."""
    for i in range(phi.shape[0]):
        if phi[i] != 0.0 or dphi[i] != 0.0:
            return True
    return False


@jit
def _modal_blocks(phi: np.ndarray, dphi: np.ndarray, kt: np.ndarray, ct: np.ndarray,
                  omega: np.ndarray, zeta: np.ndarray, speed: float, k: np.ndarray,
                  c: np.ndarray, on: np.ndarray) -> None:
    """Modal blocks ``k``, ``c`` (n_m, n_m) of one step's stiffness and damping, and which
    wheels touch the bridge (``on``, n_w), from the wheels' phi, dphi (n_w, n_m)."""
    n_w, n_m = phi.shape
    k[:, :] = 0.0
    c[:, :] = 0.0
    for i in range(n_m):
        k[i, i] = omega[i] * omega[i]
        c[i, i] = 2.0 * zeta[i] * omega[i]
    for w in range(n_w):
        on[w] = _touches(phi[w], dphi[w])
        if not on[w]:
            continue  # a wheel off the bridge adds only zeros
        kw, cw = kt[w], ct[w]
        for i in range(n_m):
            pk, pc = phi[w, i] * kw, phi[w, i] * cw
            for j in range(n_m):
                k[i, j] += pk * phi[w, j] + speed * pc * dphi[w, j]
                c[i, j] += pc * phi[w, j]


@jit
def _coupled_step(phi: np.ndarray, dphi: np.ndarray, kt: np.ndarray, ct: np.ndarray,
                  e: np.ndarray, omega: np.ndarray, zeta: np.ndarray, k_v: np.ndarray,
                  c_v: np.ndarray, speed: float, k: np.ndarray, c: np.ndarray) -> None:
    """Stiffness ``k`` and damping ``c`` (n, n) of one step, wheels' phi, dphi (n_w, n_m)."""
    n_w, n_m = phi.shape
    n_v = k_v.shape[0]
    k[:, :] = 0.0
    c[:, :] = 0.0
    on = np.empty(n_w, dtype=np.bool_)
    _modal_blocks(phi, dphi, kt, ct, omega, zeta, speed, k[:n_m, :n_m], c[:n_m, :n_m], on)
    for w in range(n_w):
        if not on[w]:
            continue
        kw, cw = kt[w], ct[w]
        for i in range(n_m):
            pk, pc = phi[w, i] * kw, phi[w, i] * cw
            for d in range(n_v):
                ew = e[w, d]
                if ew != 0.0:
                    k[i, n_m + d] -= pk * ew
                    c[i, n_m + d] -= pc * ew
                    k[n_m + d, i] -= (pk + speed * cw * dphi[w, i]) * ew
                    c[n_m + d, i] -= pc * ew
    for a in range(n_v):
        for b in range(n_v):
            k[n_m + a, n_m + b] = k_v[a, b]
            c[n_m + a, n_m + b] = c_v[a, b]


@jit
def coupled_matrices(phi: np.ndarray, dphi: np.ndarray, kt: np.ndarray, ct: np.ndarray,
                     e: np.ndarray, omega: np.ndarray, zeta: np.ndarray, k_v: np.ndarray,
                     c_v: np.ndarray, speed: float) -> tuple[np.ndarray, np.ndarray]:
    """Stiffness and damping (n_s, n, n) of the modal bridge and the vehicle coupled through
    the tyres (``modal_solver._coupled_matrices`` has the equations), one step at a time."""
    n_s, _, n_m = phi.shape
    n = n_m + k_v.shape[0]
    kc = np.empty((n_s, n, n))
    cc = np.empty((n_s, n, n))
    for t in range(n_s):
        _coupled_step(phi[t], dphi[t], kt, ct, e, omega, zeta, k_v, c_v, speed, kc[t], cc[t])
    return kc, cc


@jit
def _inverse(a: np.ndarray) -> np.ndarray:
    """a^-1 (n, n) column by column with :func:`_solve_in_place` (``a`` is kept)."""
    n = a.shape[0]
    inv = np.empty((n, n))
    work = np.empty((n, n))
    col = np.empty(n)
    for j in range(n):
        for r in range(n):
            col[r] = 0.0
            for c in range(n):
                work[r, c] = a[r, c]
        col[j] = 1.0
        _solve_in_place(work, col)
        for r in range(n):
            inv[r, j] = col[r]
    return inv


@jit
def _vehicle_block(m: np.ndarray, k_v: np.ndarray, c_v: np.ndarray, e: np.ndarray, n_m: int,
                   a0: float, a1: float) -> tuple:
    """The constant vehicle block of the coupled steps: the vehicle's mass M_v, the vehicle
    block a0 M_v + a1 C_v - K_v of the right-hand side, D^-1 (D = K_v + a0 M_v + a1 C_v),
    D^-1 e_w (n_v, n_w) and e_w^T D^-1 e_w' (n_w, n_w); ``m`` is the coupled mass."""
    n_v, n_w = k_v.shape[0], e.shape[0]
    m_v = np.empty((n_v, n_v))
    d_v = np.empty((n_v, n_v))
    p_v = np.empty((n_v, n_v))
    for a in range(n_v):
        for b in range(n_v):
            m_v[a, b] = m[n_m + a, n_m + b]
            d_v[a, b] = k_v[a, b] + a0 * m_v[a, b] + a1 * c_v[a, b]
            p_v[a, b] = a0 * m_v[a, b] + a1 * c_v[a, b] - k_v[a, b]
    d_inv = _inverse(d_v)
    d_e = np.zeros((n_v, n_w))
    h_ww = np.zeros((n_w, n_w))
    for w in range(n_w):
        for a in range(n_v):
            for b in range(n_v):
                d_e[a, w] += d_inv[a, b] * e[w, b]
    for w in range(n_w):
        for w2 in range(n_w):
            for a in range(n_v):
                h_ww[w, w2] += e[w, a] * d_e[a, w2]
    return m_v, p_v, d_inv, d_e, h_ww


@jit
def _first_states(n_s: int, x0: np.ndarray, v0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Displacement and velocity histories (n_s, n) with their first rows ``x0``, ``v0``."""
    n = x0.shape[0]
    x = np.empty((n_s, n))
    v = np.empty((n_s, n))
    for j in range(n):
        x[0, j], v[0, j] = x0[j], v0[j]
    return x, v


@jit
def coupled_newmark(m: np.ndarray, phi: np.ndarray, dphi: np.ndarray, kt: np.ndarray,
                    ct: np.ndarray, e: np.ndarray, omega: np.ndarray, zeta: np.ndarray,
                    k_v: np.ndarray, c_v: np.ndarray, speed: float, f: np.ndarray,
                    x0: np.ndarray, v0: np.ndarray, a0: float, a1: float
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The Newmark steps of :func:`newmark_time_varying` through the matrices of
    :func:`coupled_matrices`, the vehicle's DOFs eliminated by blocks.

    K* = [[A, B], [C, D]] with the vehicle block D = K_v + a0 M_v + a1 C_v the same at every
    step and B, C sums over the wheels on the bridge (``kernels.coupled_newmark`` has the
    algebra). D is inverted once; each step solves the (n_m, n_m) Schur complement
    A - B D^-1 C, formed from the wheels on the bridge, then the vehicle DOFs. ``m`` is the
    coupled mass, the identity on the modes. Returns x, v (n_s, n) and the last step's
    stiffness and damping (n, n).
    """
    n_s, n = f.shape
    n_w, n_m = phi.shape[1], phi.shape[2]
    n_v = n - n_m
    x, v = _first_states(n_s, x0, v0)
    m_v, p_v, d_inv, d_e, h_ww = _vehicle_block(m, k_v, c_v, e, n_m, a0, a1)
    g = kt + a1 * ct
    k0, c0 = np.empty((n_m, n_m)), np.empty((n_m, n_m))
    k1, c1 = np.empty((n_m, n_m)), np.empty((n_m, n_m))
    on0, on1 = np.empty(n_w, dtype=np.bool_), np.empty(n_w, dtype=np.bool_)
    s_mat = np.empty((n_m, n_m))
    rhs_m, rhs_v, y = np.empty(n_m), np.empty(n_v), np.empty(n_v)
    h = np.empty((n_w, n_m))
    t_w = np.empty(n_m)
    _modal_blocks(phi[0], dphi[0], kt, ct, omega, zeta, speed, k0, c0, on0)
    for i in range(n_s - 1):
        _modal_blocks(phi[i + 1], dphi[i + 1], kt, ct, omega, zeta, speed, k1, c1, on1)
        xm, xv, vm, vv = x[i, :n_m], x[i, n_m:], v[i, :n_m], v[i, n_m:]
        p0, dp0, p1, dp1 = phi[i], dphi[i], phi[i + 1], dphi[i + 1]
        # right-hand side, modal rows, and the Schur complement's A
        for r in range(n_m):
            acc = f[i, r] + f[i + 1, r]
            for j in range(n_m):
                a1c = a1 * c1[r, j]
                acc += (a1c - k0[r, j]) * xm[j] + (c1[r, j] - c0[r, j]) * vm[j]
                s_mat[r, j] = k1[r, j] + a1c
            s_mat[r, r] += a0
            rhs_m[r] = acc + a0 * xm[r] + 2.0 * a1 * vm[r]
        # right-hand side, vehicle rows
        for a in range(n_v):
            acc = f[i, n_m + a] + f[i + 1, n_m + a]
            for b in range(n_v):
                acc += p_v[a, b] * xv[b] + 2.0 * a1 * m_v[a, b] * vv[b]
            rhs_v[a] = acc
        # the tyres' coupling terms of both: -(a1 C_1 - K_0) and -(C_1 - C_0) off the diagonal
        for w in range(n_w):
            ex = ev = 0.0
            for d in range(n_v):
                ex += e[w, d] * xv[d]
                ev += e[w, d] * vv[d]
            if on1[w]:
                px = pv = 0.0
                for j in range(n_m):
                    px += p1[w, j] * xm[j]
                    pv += p1[w, j] * vm[j]
                cm = -ct[w] * (a1 * ex + ev)
                for r in range(n_m):
                    rhs_m[r] += p1[w, r] * cm
                cv = -ct[w] * (a1 * px + pv)
                for d in range(n_v):
                    rhs_v[d] += e[w, d] * cv
            if on0[w]:
                qx = qv = 0.0
                for j in range(n_m):
                    qx += (kt[w] * p0[w, j] + speed * ct[w] * dp0[w, j]) * xm[j]
                    qv += ct[w] * p0[w, j] * vm[j]
                cm = kt[w] * ex + ct[w] * ev
                for r in range(n_m):
                    rhs_m[r] += p0[w, r] * cm
                for d in range(n_v):
                    rhs_v[d] += e[w, d] * (qx + qv)
        # eliminate the vehicle: y = D^-1 rhs_v; S = A - sum g_w phi_w H_ww' h_w'^T
        for a in range(n_v):
            acc = 0.0
            for b in range(n_v):
                acc += d_inv[a, b] * rhs_v[b]
            y[a] = acc
        for w in range(n_w):
            if on1[w]:
                for j in range(n_m):
                    h[w, j] = g[w] * p1[w, j] + speed * ct[w] * dp1[w, j]
        for w in range(n_w):
            if not on1[w]:
                continue
            for j in range(n_m):
                t_w[j] = 0.0
            for w2 in range(n_w):
                if on1[w2] and h_ww[w, w2] != 0.0:
                    for j in range(n_m):
                        t_w[j] += h_ww[w, w2] * h[w2, j]
            ey = 0.0
            for d in range(n_v):
                ey += e[w, d] * y[d]
            for r in range(n_m):
                gp = g[w] * p1[w, r]
                rhs_m[r] += gp * ey
                for j in range(n_m):
                    s_mat[r, j] -= gp * t_w[j]
        _solve_in_place(s_mat, rhs_m)
        x_new, v_new = x[i + 1], v[i + 1]
        for r in range(n_m):
            x_new[r] = rhs_m[r]
        for a in range(n_v):
            x_new[n_m + a] = y[a]
        for w in range(n_w):
            if on1[w]:
                hx = 0.0
                for j in range(n_m):
                    hx += h[w, j] * rhs_m[j]
                for a in range(n_v):
                    x_new[n_m + a] += d_e[a, w] * hx
        for j in range(n):
            v_new[j] = a1 * (x_new[j] - x[i, j]) - v[i, j]
        k0, k1 = k1, k0
        c0, c1 = c1, c0
        on0, on1 = on1, on0
    k_last, c_last = np.empty((n, n)), np.empty((n, n))
    _coupled_step(phi[n_s - 1], dphi[n_s - 1], kt, ct, e, omega, zeta, k_v, c_v, speed,
                  k_last, c_last)
    return x, v, k_last, c_last


@jit
def linear_recurrence(columns: np.ndarray, x0: np.ndarray, g: np.ndarray) -> np.ndarray:
    """(n_steps, m): x_0 = x0, x_{n+1} = T x_n + g_n, one step after the other; ``columns``
    is T transposed (row j: column j of T)."""
    n_g, m = g.shape
    y = np.empty((n_g + 1, m))
    for i in range(m):
        y[0, i] = x0[i]
    for n in range(n_g):
        for i in range(m):
            y[n + 1, i] = g[n, i]
        for j in range(m):  # column by column: the loop over i vectorises, sums stay in order
            xj = y[n, j]
            for i in range(m):
                y[n + 1, i] += columns[j, i] * xj
    return y
