"""Vehicle-bridge interaction: the bridge system, crossing kinematics, the response record and
the static case, shared by the two dynamic solvers.

Both solvers integrate the same discrete equations (Newmark, constant average acceleration) of
vehicle and bridge coupled at the tyres:

- :func:`campaign.physics.solvers.uncoupled_solver.solve_uncoupled` is the study's algorithm (its
  Section 2.4): vehicle and full FE bridge are solved separately and iterated within each time
  step, the first iteration from the road profile only, until the bridge deflections of two
  consecutive iterations differ by less than ``tolerance`` times their maximum.
- :func:`campaign.physics.solvers.modal_solver.solve_modal` solves vehicle and bridge together, the
  bridge in its lowest modes; the quasi-static part of the truncated modes is added back exactly
  (static correction / mode acceleration method), so the moments under the wheels converge.

Contact velocity includes the convective term: z' = w_b' + v dw_b/dx - v dr/dx.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from campaign.physics.bridges.bridge import Bridge, Modes, modes, rayleigh_coefficients
from campaign.physics.bridges.influence import LineInfluence, line_influence
from campaign.physics.solvers.newmark import Newmark, integrate_linear
from campaign.physics.vehicles.vehicle_model import Vehicle


class SolverError(RuntimeError):
    """A crossing could not be integrated (divergence, non-finite response)."""


@dataclass(frozen=True, eq=False)
class BridgeSystem:
    """A bridge with everything the solvers reuse across crossings (built once).

    Attributes
    ----------
    bridge : Bridge
    damping_ratio : float
    alpha, beta : float
        Rayleigh coefficients from the first two modes (1/s, s).
    modes : Modes
        All modes kept by the modal solver.
    all_first_two : ndarray (2,)
        The first two circular frequencies (rad/s) used for Rayleigh damping.
    output : scipy.sparse.csr_matrix (n_out, n_free)
        Moments at nodes (component-major), then deflection at the probe points.
    n_probe : int
        Number of deflection probes at the end of ``output``.
    first_release : bool
        True for the one-span deck at skew 0 (and any bridge that is not continuous or skew):
        the modal solver keeps the first release's arithmetic, bit for bit (its coupled steps by
        dense elimination, :func:`~campaign.physics.compiled.kernels.coupled_newmark`, and the
        outputs by one product with :meth:`output_operator`). False (the continuous and skew
        decks): each step's Schur complement is solved as a diagonal plus the wheels'
        low-rank terms (:func:`campaign.physics.compiled.kernels.coupled_newmark_low_rank`) and
        the outputs are the modal product plus the loaded rows of :meth:`influence_rows`. The
        two agree to round-off.
    """

    bridge: Bridge
    damping_ratio: float
    alpha: float
    beta: float
    modes: Modes
    output: sp.csr_matrix
    n_probe: int
    k_lu: object
    output_modes: np.ndarray
    first_release: bool = True
    _lines: dict = field(default_factory=dict)
    _mode_lines: dict = field(default_factory=dict)
    _operators: dict = field(default_factory=dict)

    def k_solve(self, rhs: np.ndarray) -> np.ndarray:
        """Static solve K X = rhs."""
        return self.k_lu.solve(rhs)

    def lines(self, ys: np.ndarray) -> LineInfluence:
        """Static line influence for loads along the lines y = ys (memoised per ys)."""
        own = self.load_outputs if hasattr(self.bridge, "moment_load_matrix") else None
        return self._line_table(self._lines, ys, self.output, self.k_solve, own)

    def output_operator(self, ys: np.ndarray) -> np.ndarray:
        """The outputs' operator on [line basis weights | modal coordinates] (n_out,
        n_basis + n_m), C-contiguous, for loads along the lines y = ys (memoised per ys).

        Column b is the outputs per unit weight b: the static line influence of :meth:`lines`
        at one basis point (output units per N), then ``output_modes`` of one mode (output
        units per unit modal coordinate). Outputs = operator @ [weights; modal].
        """
        key = ("operator", *np.round(np.asarray(ys, dtype=float), 9))
        if key not in self._operators:
            values = self.lines(ys).values
            self._operators[key] = np.concatenate(
                [values.reshape(values.shape[0], -1), self.output_modes], axis=1)
        return self._operators[key]

    def influence_rows(self, ys: np.ndarray) -> np.ndarray:
        """The static line influence of :meth:`lines` as rows (n_basis, n_out), contiguous:
        row b is the outputs per unit weight at basis point b (output units per N); memoised
        per ys."""
        key = ("rows", *np.round(np.asarray(ys, dtype=float), 9))
        if key not in self._operators:
            values = self.lines(ys).values
            self._operators[key] = np.ascontiguousarray(values.reshape(values.shape[0], -1).T)
        return self._operators[key]

    def load_outputs(self, x: np.ndarray, y: np.ndarray) -> np.ndarray | None:
        """The loads' own part of the outputs (n_out, n_points) per unit load at (x, y), or None.

        A bridge with ``moment_load_matrix`` (the beam's fixed-end moments) adds it to its
        moment rows; the probe deflections have none.
        """
        direct = getattr(self.bridge, "moment_load_matrix", None)
        if direct is None:
            return None
        part = direct(np.asarray(x, dtype=float), np.asarray(y, dtype=float)).toarray()
        return np.vstack([part, np.zeros((self.n_probe, part.shape[1]))])

    def mode_lines(self, ys: np.ndarray) -> LineInfluence:
        """The kept mode shapes along the lines y = ys, exactly (memoised per ys).

        A mode shape along a line y = const is a cubic in x inside every element (as the
        static response is, see :mod:`campaign.physics.bridges.influence`), so four values per
        element
        give it, and its x-slope, anywhere on the line.
        """
        return self._line_table(self._mode_lines, ys, self.modes.shapes.T, lambda loads: loads)

    def _line_table(self, memo: dict, ys: np.ndarray, output, solve,
                    direct=None) -> LineInfluence:
        """``output @ solve(load matrix)`` (plus ``direct``, the loads' own part) at the basis
        points of the lines ys, memoised."""
        key = tuple(np.round(np.asarray(ys, dtype=float), 9))
        if key not in memo:
            if hasattr(self.bridge, "line_edges"):  # a skew deck: element edges per line
                edges = self.bridge.line_edges(np.array(key))
            else:
                edges = np.unique(np.round(self.bridge.node_x, 9))
            memo[key] = line_influence(output, solve, self.bridge.load_matrix, edges,
                                       np.array(key), direct)
        return memo[key]


def build_system(
    bridge: Bridge,
    damping_ratio: float,
    cutoff_hz: float = np.inf,
    probes: tuple[tuple[float, float], ...] = (),
    max_modes: int | None = None,
) -> BridgeSystem:
    """Modes, Rayleigh damping, factorisation and output operators of a bridge.

    Parameters
    ----------
    bridge : Bridge
    damping_ratio : float
        Rayleigh damping ratio at the first two modes (-).
    cutoff_hz : float
        Keep the modes below this frequency (Hz) for the modal solver (at least two).
    probes : tuple of (x, y)
        Points whose deflection (m) is recorded after the moments.
    max_modes : int, optional
        Upper bound on the number of modes computed.
    """
    n_free = bridge.K.shape[0]
    count = min(n_free, 40 if max_modes is None else max_modes)
    md = modes(bridge, count)
    while md.frequencies_hz[-1] < cutoff_hz and count < n_free and max_modes is None:
        count = min(n_free, 2 * count)
        md = modes(bridge, count)
    keep = max(2, int(np.sum(md.frequencies_hz < cutoff_hz)))
    alpha, beta = rayleigh_coefficients(md.omega[0], md.omega[1], damping_ratio)
    kept = Modes(omega=md.omega[:keep], shapes=md.shapes[:, :keep])
    out = bridge.moment_operator()
    if probes:
        px, py = (np.array(v, dtype=float) for v in zip(*probes, strict=True))
        out = sp.vstack([out, bridge.load_matrix(px, py).T]).tocsr()
    lu = spla.splu(sp.csc_matrix(bridge.K))
    return BridgeSystem(
        bridge=bridge,
        damping_ratio=damping_ratio,
        alpha=alpha,
        beta=beta,
        modes=kept,
        output=out,
        n_probe=len(probes),
        k_lu=lu,
        output_modes=np.asarray(out @ kept.shapes),
        first_release=_first_release_form(bridge),
    )


def _first_release_form(bridge: Bridge) -> bool:
    """Whether ``bridge`` is not a continuous or skew deck (a one-span plate or beam at skew 0,
    or any other bridge): its crossings keep the first release's arithmetic."""
    from campaign.physics.bridges.continuous import ContinuousBeamModel
    from campaign.physics.bridges.continuous_plate import ContinuousPlateModel

    return not isinstance(bridge, ContinuousPlateModel | ContinuousBeamModel)


@dataclass(frozen=True, eq=False)
class Kinematics:
    """Where every wheel is at every time step, and the road under it.

    Attributes
    ----------
    t : ndarray (n_t,)
        Time (s); t = 0 with the front axle ``approach`` metres before the bridge.
    x_front : ndarray (n_t,)
        Front axle position (m, bridge coordinates).
    x : ndarray (n_t, n_w)
        Wheel positions (m).
    y : ndarray (n_w,)
        Wheel lateral positions on the deck (m).
    r, r_dot : ndarray (n_t, n_w)
        Road elevation under each wheel (m, upward) and its time derivative (m/s).
    speed : float
        m/s.
    first_on : int
        First step with a wheel on the bridge (x >= 0).
    wheel_speed : ndarray (n_w,), optional
        Each wheel's speed (m/s) where the vehicles run at their own speeds (then ``speed``
        moves only ``x_front``); None when every wheel runs at ``speed``.
    """

    t: np.ndarray
    x_front: np.ndarray
    x: np.ndarray
    y: np.ndarray
    r: np.ndarray
    r_dot: np.ndarray
    speed: float
    first_on: int
    wheel_speed: np.ndarray | None = None


def kinematics(vehicle: Vehicle, bridge_length: float, y_centre: float, speed: float,
               dt: float, approach: float, road=None, free_vibration: float = 0.0) -> Kinematics:
    """Time grid of a crossing: from ``approach`` m before the bridge until ``free_vibration`` s
    after the last axle leaves it.

    Parameters
    ----------
    vehicle : Vehicle
    bridge_length : float
        Span (m).
    y_centre : float
        y of the vehicle centreline on the deck (m).
    speed : float
        Constant speed (m/s).
    dt : float
        Time step (s).
    approach : float
        Distance the front axle travels before reaching the bridge (m).
    road : RoadProfile, optional
        Road under the wheel tracks (``elevation_at``/``slope_at``); smooth if None. It must
        cover the wheels until the end of the record, ``speed * free_vibration`` m past the
        last axle's exit.
    free_vibration : float
        Time the record continues after the last axle leaves the bridge (s, >= 0): the
        vehicle drives on along the road while the bridge vibrates freely.
    """
    if free_vibration < 0:
        raise ValueError(f"free_vibration must be >= 0 s, not {free_vibration}")
    if speed <= 0:
        raise ValueError(f"speed must be > 0, not {speed}")
    if vehicle.wheel_speed is not None:
        return _own_speed_kinematics(vehicle, bridge_length, y_centre, speed, dt, approach, road,
                                     free_vibration)
    travel = approach + bridge_length + vehicle.length + speed * free_vibration
    n_t = int(np.ceil(travel / (speed * dt))) + 1
    t = np.arange(n_t) * dt
    x_front = -approach + speed * t
    x = x_front[:, None] - vehicle.wheel_x[None, :]
    y = y_centre + vehicle.wheel_y
    if road is None:
        r = np.zeros_like(x)
        r_dot = np.zeros_like(x)
    else:
        track = np.broadcast_to(vehicle.wheel_track(), x.shape)
        r = road.elevation_at(track, x)
        r_dot = speed * road.slope_at(track, x)
    first_on = int(np.argmax(x_front >= 0.0))
    return Kinematics(t, x_front, x, y, r, r_dot, speed, first_on)


def wheel_speeds(vehicle: Vehicle, speed: float) -> np.ndarray:
    """Each wheel's speed (m/s): its own, else ``speed``."""
    own = vehicle.wheel_speed
    return np.full(vehicle.n_wheels, float(speed)) if own is None else np.where(
        np.isnan(own), float(speed), own)


def record_steps(vehicle: Vehicle, bridge_length: float, speed: float, dt: float,
                 approach: float, free_vibration: float) -> int:
    """Time steps of a record of vehicles at their own speeds: until ``free_vibration`` s after
    the last wheel to leave the bridge has left it, every wheel at its own speed from
    ``approach`` m (plus its distance behind the front axle) before the bridge (the single
    speed's count, and its rounding, when every wheel runs at ``speed``)."""
    v = wheel_speeds(vehicle, speed)
    travel = approach + bridge_length + vehicle.wheel_x + v * free_vibration
    return int(np.ceil(np.max(travel / (v * dt)))) + 1


def _own_speed_kinematics(vehicle: Vehicle, bridge_length: float, y_centre: float, speed: float,
                          dt: float, approach: float, road, free_vibration: float) -> Kinematics:
    """:func:`kinematics` of vehicles at their own speeds: wheel w at
    x = (-approach + v_w t) - wheel_x, the record of :func:`record_steps`."""
    v = wheel_speeds(vehicle, speed)
    t = np.arange(record_steps(vehicle, bridge_length, speed, dt, approach, free_vibration)) * dt
    x = (-approach + t[:, None] * v[None, :]) - vehicle.wheel_x[None, :]
    y = y_centre + vehicle.wheel_y
    if road is None:
        r, r_dot = np.zeros_like(x), np.zeros_like(x)
    else:
        track = np.broadcast_to(vehicle.wheel_track(), x.shape)
        r, r_dot = road.elevation_at(track, x), v * road.slope_at(track, x)
    first_on = int(np.argmax(np.any(x >= 0.0, axis=1)))
    return Kinematics(t, -approach + speed * t, x, y, r, r_dot, speed, first_on, v)


@dataclass(frozen=True, eq=False)
class Response:
    """Result of one analysis over the steps from the first wheel on the bridge to the end.

    The record ends ``free_vibration`` s after the last axle leaves (see :func:`kinematics`).

    Attributes
    ----------
    t, x_front : ndarray (n_rec,)
        Time (s) and front axle position (m) of every recorded step.
    outputs : ndarray (n_rec, n_out)
        Moments at the nodes (N m/m or N m; component-major) then probe deflections (m).
    wheel_forces : ndarray (n_rec, n_w)
        Tyre forces on the road or bridge (N, downward).
    min_tyre_force : float
        Smallest tyre force over the whole run, approach included (N).
    iterations : ndarray of int (n_rec,)
        Interaction iterations per step (1 for the modal solver).
    converged : bool
        Every step met the iteration tolerance.
    """

    t: np.ndarray
    x_front: np.ndarray
    outputs: np.ndarray
    wheel_forces: np.ndarray
    min_tyre_force: float
    iterations: np.ndarray
    converged: bool

    @property
    def contact_loss(self) -> bool:
        """A tyre force turned negative somewhere."""
        return bool(self.min_tyre_force < 0.0)


def approach_response(vehicle: Vehicle, kin: Kinematics, scheme: Newmark
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Vehicle alone on the rigid road up to the first step with a wheel on the bridge.

    Returns
    -------
    u, v, a : ndarray (n1, n_v)
        Vehicle displacements (m, rad), velocities and accelerations of the approach steps.
    min_force : float
        Smallest tyre force of the approach (N; inf without wheels).
    """
    e = vehicle.tyre_matrix()
    n1 = max(kin.first_on, 1)
    g = vehicle.kt * kin.r[:n1] + vehicle.ct * kin.r_dot[:n1]  # (n1, n_w)
    f = -g @ e
    if vehicle.n_dof:
        u0 = np.linalg.solve(vehicle.K, -(vehicle.kt * kin.r[0]) @ e)
    else:
        u0 = np.zeros(0)
    u, v, a = integrate_linear(vehicle.M, vehicle.C, vehicle.K, f, u0, np.zeros_like(u0), scheme)
    force = vehicle.static_load + vehicle.kt * (u @ e.T + kin.r[:n1]) + vehicle.ct * (
        v @ e.T + kin.r_dot[:n1]
    )
    return u, v, a, float(force.min()) if force.size else np.inf


def check_finite(arr: np.ndarray, what: str) -> None:
    """Raise :class:`SolverError` when ``arr`` holds a non-finite value."""
    if not np.all(np.isfinite(arr)):
        raise SolverError(f"non-finite {what}: the integration diverged")


def static_response(system: BridgeSystem, vehicle: Vehicle, y_centre: float,
                    x_front: np.ndarray) -> np.ndarray:
    """Static outputs (n_pos, n_out) with the static wheel loads at every front-axle position.

    All positions at once: one matrix product with the line influence (no solve per position).
    """
    x = np.asarray(x_front, dtype=float)
    x = x[:, None] - vehicle.wheel_x[None, :] if x.ndim == 1 else x  # or each wheel's (n, n_w)
    y = y_centre + vehicle.wheel_y
    ys = np.unique(y)
    lines = system.lines(ys)
    force = np.broadcast_to(vehicle.static_load, x.shape)
    return lines.response(x, np.searchsorted(ys, y), force)
