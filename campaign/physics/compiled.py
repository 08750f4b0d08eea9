"""The numba-compiled loops behind :mod:`campaign.physics.kernels` (imported only when used).

Each loop runs one node (or one time step) at a time in float64, so its working set stays in
the CPU's cache and no (steps x nodes x planes) array is ever formed. Compiled code is cached on
disk (``cache=True``): a new process loads it instead of compiling it again.
"""

from __future__ import annotations

import numba
import numpy as np

_jit = numba.njit(cache=True, nogil=True)


@numba.njit(cache=True, nogil=True, fastmath={"nnan", "ninf", "nsz"})
def plane_sweep(mx_t: np.ndarray, my_t: np.ndarray, mxy_t: np.ndarray,
                basis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Max and min over time of (p, q, r) @ basis per node; histories (n_nodes, n_t).

    The fast-math flags only let max and min assume no NaN (the histories are checked finite);
    no product or sum is reordered or fused, so every plane value is the numpy formula's.
    """
    n_nodes, n_t = mx_t.shape
    n_rows = basis.shape[1]
    hi = np.empty((n_nodes, n_rows))
    lo = np.empty((n_nodes, n_rows))
    b_p, b_q, b_r = basis[0].copy(), basis[1].copy(), basis[2].copy()
    top = np.empty(n_rows)
    bottom = np.empty(n_rows)
    for node in range(n_nodes):
        top[:] = -np.inf
        bottom[:] = np.inf
        for step in range(n_t):
            p = 0.5 * (mx_t[node, step] + my_t[node, step])
            q = 0.5 * (mx_t[node, step] - my_t[node, step])
            r = mxy_t[node, step]
            for j in range(n_rows):
                v = p * b_p[j] + q * b_q[j] + r * b_r[j]
                top[j] = max(top[j], v)
                bottom[j] = min(bottom[j], v)
        hi[node] = top
        lo[node] = bottom
    return hi, lo


@numba.njit(cache=True, nogil=True, fastmath={"nnan", "ninf", "nsz"})
def quarter_plane_sweep(mx_t: np.ndarray, my_t: np.ndarray, mxy_t: np.ndarray,
                        c2: np.ndarray, s2: np.ndarray) -> np.ndarray:
    """Envelopes (n_nodes, 12, n_q) of p + u, p - u, p - w, p + w, u and w over time.

    u = q cos 2t - r sin 2t and w = q sin 2t + r cos 2t at the n_q orientations t of the first
    quarter (``c2``, ``s2`` their double-angle cosines and sines); rows 2k and 2k + 1 are the
    max and min of the k-th quantity. These give m_n and m_nt on all four quarters (see
    ``kernels.plane_sweep_quarters``). Four time steps per pass: each envelope value is loaded
    and stored once per four steps (a max or min is exact, so the grouping changes nothing).
    """
    n_nodes, n_t = mx_t.shape
    n_q = c2.shape[0]
    out = np.empty((n_nodes, 12, n_q))
    env = np.empty((12, n_q))
    for node in range(n_nodes):
        for k in range(6):
            env[2 * k, :] = -np.inf
            env[2 * k + 1, :] = np.inf
        mx, my, mxy = mx_t[node], my_t[node], mxy_t[node]
        last = n_t - 1
        for step in range(0, n_t, 4):
            # a count that is not a multiple of 4 repeats the last step: the same envelope
            t0, t1, t2, t3 = step, min(step + 1, last), min(step + 2, last), min(step + 3, last)
            p0, q0, r0 = 0.5 * (mx[t0] + my[t0]), 0.5 * (mx[t0] - my[t0]), mxy[t0]
            p1, q1, r1 = 0.5 * (mx[t1] + my[t1]), 0.5 * (mx[t1] - my[t1]), mxy[t1]
            p2, q2, r2 = 0.5 * (mx[t2] + my[t2]), 0.5 * (mx[t2] - my[t2]), mxy[t2]
            p3, q3, r3 = 0.5 * (mx[t3] + my[t3]), 0.5 * (mx[t3] - my[t3]), mxy[t3]
            for j in range(n_q):  # written out: a helper per quantity stops vectorisation
                cj = c2[j]
                sj = s2[j]
                u0, w0 = q0 * cj - r0 * sj, q0 * sj + r0 * cj
                u1, w1 = q1 * cj - r1 * sj, q1 * sj + r1 * cj
                u2, w2 = q2 * cj - r2 * sj, q2 * sj + r2 * cj
                u3, w3 = q3 * cj - r3 * sj, q3 * sj + r3 * cj
                a0, a1, a2, a3 = p0 + u0, p1 + u1, p2 + u2, p3 + u3
                b0, b1, b2, b3 = p0 - u0, p1 - u1, p2 - u2, p3 - u3
                c0, c1, c2_, c3 = p0 - w0, p1 - w1, p2 - w2, p3 - w3
                d0, d1, d2, d3 = p0 + w0, p1 + w1, p2 + w2, p3 + w3
                env[0, j] = max(env[0, j], max(max(a0, a1), max(a2, a3)))
                env[1, j] = min(env[1, j], min(min(a0, a1), min(a2, a3)))
                env[2, j] = max(env[2, j], max(max(b0, b1), max(b2, b3)))
                env[3, j] = min(env[3, j], min(min(b0, b1), min(b2, b3)))
                env[4, j] = max(env[4, j], max(max(c0, c1), max(c2_, c3)))
                env[5, j] = min(env[5, j], min(min(c0, c1), min(c2_, c3)))
                env[6, j] = max(env[6, j], max(max(d0, d1), max(d2, d3)))
                env[7, j] = min(env[7, j], min(min(d0, d1), min(d2, d3)))
                env[8, j] = max(env[8, j], max(max(u0, u1), max(u2, u3)))
                env[9, j] = min(env[9, j], min(min(u0, u1), min(u2, u3)))
                env[10, j] = max(env[10, j], max(max(w0, w1), max(w2, w3)))
                env[11, j] = min(env[11, j], min(min(w0, w1), min(w2, w3)))
        out[node] = env
    return out


@numba.njit(cache=True, nogil=True, inline="always")
def _bottom(mx: float, my: float, mxy: float) -> tuple[float, float]:
    """Sagging Wood-Armer moments of one state (>= 0), the branches of ``planes.wood_armer``."""
    a = abs(mxy)
    x_star, y_star = mx + a, my + a
    if my + a < 0.0:
        x_star = mx + abs(mxy * mxy / my)
    if mx + a < 0.0:
        y_star = my + abs(mxy * mxy / mx)
    return max(x_star, 0.0), max(y_star, 0.0)


@_jit
def wood_armer_sweep(mx_t: np.ndarray, my_t: np.ndarray, mxy_t: np.ndarray) -> np.ndarray:
    """(4, n_nodes): max bottom m_x, m_y (>= 0) and min top m_x, m_y (<= 0) over time.

    Histories are (n_nodes, n_t) rows.
    """
    n_nodes, n_t = mx_t.shape
    out = np.empty((4, n_nodes))
    for node in range(n_nodes):
        xb = yb = xt = yt = 0.0
        for step in range(n_t):
            mx, my, mxy = mx_t[node, step], my_t[node, step], mxy_t[node, step]
            b_x, b_y = _bottom(mx, my, mxy)
            t_x, t_y = _bottom(-mx, -my, -mxy)
            xb, yb = max(xb, b_x), max(yb, b_y)
            xt, yt = max(xt, t_x), max(yt, t_y)
        out[0, node], out[1, node] = xb, yb
        # 0.0 - x rather than -x so that "no top steel" is +0.0, as in the numpy code.
        out[2, node], out[3, node] = 0.0 - xt, 0.0 - yt
    return out


@_jit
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


@_jit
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


@_jit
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


@_jit
def _touches(phi: np.ndarray, dphi: np.ndarray) -> bool:
    """Whether a wheel's mode shapes or slopes (n_m,) are not all zero (it is on the bridge)."""
    for i in range(phi.shape[0]):
        if phi[i] != 0.0 or dphi[i] != 0.0:
            return True
    return False


@_jit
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


@_jit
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


@_jit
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


@_jit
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


@_jit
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
    x = np.empty((n_s, n))
    v = np.empty((n_s, n))
    for j in range(n):
        x[0, j], v[0, j] = x0[j], v0[j]
    m_v = np.empty((n_v, n_v))  # the vehicle's mass, D = K_v + a0 M_v + a1 C_v, and the
    d_v = np.empty((n_v, n_v))  # vehicle block of a0 M + a1 C - K
    p_v = np.empty((n_v, n_v))
    for a in range(n_v):
        for b in range(n_v):
            m_v[a, b] = m[n_m + a, n_m + b]
            d_v[a, b] = k_v[a, b] + a0 * m_v[a, b] + a1 * c_v[a, b]
            p_v[a, b] = a0 * m_v[a, b] + a1 * c_v[a, b] - k_v[a, b]
    d_inv = _inverse(d_v)
    d_e = np.zeros((n_v, n_w))  # D^-1 e_w
    h_ww = np.zeros((n_w, n_w))  # e_w^T D^-1 e_w'
    for w in range(n_w):
        for a in range(n_v):
            for b in range(n_v):
                d_e[a, w] += d_inv[a, b] * e[w, b]
    for w in range(n_w):
        for w2 in range(n_w):
            for a in range(n_v):
                h_ww[w, w2] += e[w, a] * d_e[a, w2]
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


@_jit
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


_LAGRANGE_POINTS = np.array([0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0])


@_jit
def _lagrange(xi: float, k: int, dx: int) -> float:
    """Weight (``dx=0``) or slope (``dx=1``, per unit xi) of cubic Lagrange basis k at xi, in
    the order of operations of ``influence.lagrange_weights`` / ``lagrange_slopes``."""
    s = _LAGRANGE_POINTS
    if dx == 0:
        acc = 1.0
        for j in range(4):
            if j != k:
                acc *= (xi - s[j]) / (s[k] - s[j])
        return acc
    scale = 1.0
    for j in range(4):
        if j != k:
            scale *= s[k] - s[j]
    acc = 0.0
    for j in range(4):
        if j != k:
            term = 1.0
            for i in range(4):
                if i != j and i != k:
                    term *= xi - s[i]
            acc += term / scale
    return acc


@_jit
def line_values_at(values: np.ndarray, edges: np.ndarray, x: np.ndarray, line: np.ndarray,
                   dx: int) -> np.ndarray:
    """(n_t, n_w, n_out): ``values`` (n_out, n_lines, n_el, 4) interpolated at loads x (n_t, n_w)
    on lines ``line`` (n_w,), or their x-derivative (``dx=1``); 0 off the edges."""
    n_out, _, n_el, _ = values.shape
    n_t, n_w = x.shape
    out = np.zeros((n_t, n_w, n_out))
    lw = np.empty(4)
    for t in range(n_t):
        for w in range(n_w):
            xv = x[t, w]
            if not (xv >= edges[0] and xv <= edges[n_el]):
                continue
            e = min(max(np.searchsorted(edges, xv, side="right") - 1, 0), n_el - 1)
            h = edges[e + 1] - edges[e]
            xi = min(max((xv - edges[e]) / h, 0.0), 1.0)
            for k in range(4):
                lw[k] = _lagrange(xi, k, dx) / (1.0 if dx == 0 else h)
            ln = line[w]
            for o in range(n_out):
                out[t, w, o] = (lw[0] * values[o, ln, e, 0] + lw[1] * values[o, ln, e, 1]
                                + lw[2] * values[o, ln, e, 2] + lw[3] * values[o, ln, e, 3])
    return out
