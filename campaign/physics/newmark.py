"""Newmark-beta time integration (the study: delta = 0.5, beta = 0.25, average acceleration).

The effective-stiffness form used throughout: for M a + C v + K u = f at every step,

    (K + a0 M + a1 C) u_{n+1} = f_{n+1} + M (a0 u_n + a2 v_n + a3 a_n)
                                        + C (a1 u_n + a4 v_n + a5 a_n),
    a_{n+1} = a0 (u_{n+1} - u_n) - a2 v_n - a3 a_n,
    v_{n+1} = v_n + dt ((1 - delta) a_n + delta a_{n+1}).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Newmark:
    """Newmark constants for a time step.

    Attributes
    ----------
    dt : float
        Time step (s).
    delta, beta : float
        Integration constants (study: 0.5 and 0.25).
    """

    dt: float
    delta: float = 0.5
    beta: float = 0.25

    @property
    def a0(self) -> float:
        """1 / (beta dt^2) (1/s^2)."""
        return 1.0 / (self.beta * self.dt**2)

    @property
    def a1(self) -> float:
        """delta / (beta dt) (1/s)."""
        return self.delta / (self.beta * self.dt)

    @property
    def a2(self) -> float:
        """1 / (beta dt) (1/s)."""
        return 1.0 / (self.beta * self.dt)

    @property
    def a3(self) -> float:
        """1 / (2 beta) - 1."""
        return 1.0 / (2.0 * self.beta) - 1.0

    @property
    def a4(self) -> float:
        """delta / beta - 1."""
        return self.delta / self.beta - 1.0

    @property
    def a5(self) -> float:
        """dt / 2 (delta / beta - 2) (s)."""
        return self.dt / 2.0 * (self.delta / self.beta - 2.0)

    def effective(self, m, c, k):
        """Effective stiffness K + a0 M + a1 C (dense or sparse, as given)."""
        return k + self.a0 * m + self.a1 * c

    def history_terms(self, u, v, a) -> tuple:
        """The two bracketed terms of the right-hand side: (M-term, C-term) vectors."""
        return (
            self.a0 * u + self.a2 * v + self.a3 * a,
            self.a1 * u + self.a4 * v + self.a5 * a,
        )

    def update(self, u_new, u, v, a) -> tuple:
        """Velocity and acceleration at n+1 from the new displacement."""
        a_new = self.a0 * (u_new - u) - self.a2 * v - self.a3 * a
        v_new = v + self.dt * ((1.0 - self.delta) * a + self.delta * a_new)
        return v_new, a_new


def integrate_linear(m, c, k, f, u0, v0, scheme: Newmark):
    """Integrate a small dense linear system with constant matrices.

    Parameters
    ----------
    m, c, k : ndarray (n, n)
        Mass, damping and stiffness matrices.
    f : ndarray (n_steps, n)
        Load at every step (step 0 is the initial time).
    u0, v0 : ndarray (n,)
        Initial displacement and velocity.
    scheme : Newmark

    Returns
    -------
    u, v, a : ndarray (n_steps, n)
    """
    n_steps, n = f.shape
    u = np.empty((n_steps, n))
    v = np.empty_like(u)
    a = np.empty_like(u)
    u[0], v[0] = u0, v0
    a[0] = np.linalg.solve(m, f[0] - c @ v0 - k @ u0) if n else u0
    if n == 0:
        return u, v, a
    keff_inv = np.linalg.inv(scheme.effective(m, c, k))
    for i in range(n_steps - 1):
        hm, hc = scheme.history_terms(u[i], v[i], a[i])
        u[i + 1] = keff_inv @ (f[i + 1] + m @ hm + c @ hc)
        v[i + 1], a[i + 1] = scheme.update(u[i + 1], u[i], v[i], a[i])
    return u, v, a
