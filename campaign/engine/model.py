"""One analysis of the study's model: build once, then static and crossing envelopes.

This is the boundary between the physics and the campaign layer: plain parameters in,
:class:`~campaign.engine.envelopes.Envelopes` out, no I/O. A job's result depends only on its
parameters and its random generator.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from campaign.engine.envelopes import Envelopes
from campaign.physics.bridges.beam import build_beam
from campaign.physics.bridges.plate import build_plate
from campaign.physics.moments.planes import plane_angles, plane_envelopes, wood_armer_envelopes
from campaign.physics.params import BeamParams, PlateParams, RoadParams, SolverParams, TruckParams
from campaign.physics.road.profiles import iso8608_profile
from campaign.physics.road.track_profiles import traffic_profile
from campaign.physics.solvers.interaction import (
    BridgeSystem,
    Response,
    build_system,
    kinematics,
    record_steps,
    static_response,
    wheel_speeds,
)
from campaign.physics.solvers.modal_solver import solve_modal
from campaign.physics.solvers.newmark import Newmark
from campaign.physics.solvers.uncoupled_solver import solve_uncoupled
from campaign.physics.vehicles.library import VehicleChoice, resolve_vehicle
from campaign.physics.vehicles.vehicle_model import Vehicle

SOLVERS = ("modal", "uncoupled")
CONTACT_LOSS_OPTIONS = ("record", "error")
ROAD_MARGIN = 2.0  # m of road generated beyond the wheels' extreme positions


class ContactLossError(RuntimeError):
    """A tyre force turned negative and the solver settings make that an error."""


@dataclass(frozen=True, eq=False)
class CrossingInfo:
    """What happened during one crossing besides the envelopes.

    Attributes
    ----------
    contact_loss : bool
        Some tyre force turned negative (the wheel would leave the road).
    min_tyre_force : float
        Smallest tyre force over the crossing, approach included (N).
    max_iterations_used : int
        Largest number of interaction iterations in a step (1 for 'modal').
    converged : bool
        Every step met the tolerance ('uncoupled'); True for 'modal'.
    n_steps : int
        Time steps integrated (approach included).
    """

    contact_loss: bool
    min_tyre_force: float
    max_iterations_used: int
    converged: bool
    n_steps: int


@dataclass(frozen=True, eq=False)
class Model:
    """Everything that does not depend on path, speed or road.

    Attributes
    ----------
    bridge_params : PlateParams or BeamParams
    vehicle_params : TruckParams, VehicleChoice, Vehicle or str
        The vehicle as given to :func:`build_model`.
    solver : SolverParams
    system : BridgeSystem
    vehicle : Vehicle
    scheme : Newmark
    theta_deg : ndarray
        Plane orientations swept (degrees); empty for a beam.
    """

    bridge_params: PlateParams | BeamParams
    vehicle_params: TruckParams | VehicleChoice | Vehicle | str
    solver: SolverParams
    system: BridgeSystem
    vehicle: Vehicle
    scheme: Newmark
    theta_deg: np.ndarray

    @property
    def is_plate(self) -> bool:
        """The bridge is a plate (planes are swept)."""
        return isinstance(self.bridge_params, PlateParams)

    def y_centre(self, path_offset: float) -> float:
        """y of the vehicle centreline (m) for a path offset from the bridge centreline (m).

        y is measured from the edge the truck is nearer to: y = width / 2 - offset.
        """
        return self.system.bridge.width / 2.0 - path_offset if self.is_plate else 0.0


def build_model(
    bridge: PlateParams | BeamParams,
    truck: TruckParams | VehicleChoice | Vehicle | str,
    solver: SolverParams,
) -> Model:
    """Assemble everything that does not depend on path, speed or road (expensive, once).

    Parameters
    ----------
    bridge : PlateParams or BeamParams
    truck : TruckParams, VehicleChoice, Vehicle or str
        The study's truck (``TruckParams``), a library vehicle (a ``VehicleChoice`` or its name,
        see ``campaign.physics.vehicles.library``) or any ``Vehicle``.
    solver : SolverParams
    """
    if solver.method not in SOLVERS:
        raise ValueError(f"solver.method must be one of {SOLVERS}, not {solver.method!r}")
    if solver.contact_loss not in CONTACT_LOSS_OPTIONS:
        raise ValueError(f"solver.contact_loss must be one of {CONTACT_LOSS_OPTIONS}")
    if not solver.free_vibration >= 0.0:
        raise ValueError(f"solver.free_vibration must be >= 0 s, not {solver.free_vibration}")
    is_plate = isinstance(bridge, PlateParams)
    model = build_plate(bridge) if is_plate else build_beam(bridge)
    system = build_system(model, bridge.damping_ratio, solver.modal_cutoff_hz)
    thetas = plane_angles(solver.theta_step_deg) if is_plate else np.zeros(0)
    return Model(
        bridge_params=bridge,
        vehicle_params=truck,
        solver=solver,
        system=system,
        vehicle=resolve_vehicle(truck),
        scheme=Newmark(solver.dt),
        theta_deg=thetas,
    )


def with_vehicle(model: Model, truck: TruckParams | VehicleChoice | Vehicle | str) -> Model:
    """The model of the same bridge and solver carrying another vehicle (cheap: the bridge's
    system is shared, only the vehicle is built); ``model`` itself if the vehicle is its own.

    The result equals ``build_model(model.bridge_params, truck, model.solver)``: the bridge's
    system does not depend on the vehicle.
    """
    if not isinstance(truck, Vehicle) and model.vehicle_params == truck:
        return model
    return replace(model, vehicle_params=truck, vehicle=resolve_vehicle(truck))


def envelopes_from_outputs(model: Model, outputs: np.ndarray) -> Envelopes:
    """Per-node envelopes (kN m/m) from moment histories (n_t, n_out) in N m/m."""
    n_moments = len(model.system.bridge.components) * model.system.bridge.node_x.size
    return _envelopes_of_moments(model, outputs[:, :n_moments] / 1e3)


def _envelopes_of_moments(model: Model, moments: np.ndarray) -> Envelopes:
    """Per-node envelopes (kN m/m) from moment histories (n_t, n_components x n_nodes) in
    kN m/m (component-major columns, as the outputs)."""
    br = model.system.bridge
    n_nodes = br.node_x.size
    comps = {
        name: moments[:, k * n_nodes : (k + 1) * n_nodes]
        for k, name in enumerate(br.components)
    }
    extremes = {name: (m.max(axis=0), m.min(axis=0)) for name, m in comps.items()}
    # max and min propagate NaN and show an infinity: finite extremes mean finite histories
    finite = all(np.isfinite(a).all() for pair in extremes.values() for a in pair)
    if model.is_plate and model.theta_deg.size:
        mn_max, mn_min, mnt_max, mnt_min = plane_envelopes(
            comps["mx"], comps["my"], comps["mxy"], model.theta_deg, finite=finite
        )
        design = wood_armer_envelopes(comps["mx"], comps["my"], comps["mxy"])
    else:
        mn_max = mn_min = mnt_max = mnt_min = np.zeros((0, n_nodes))
        design = {}
    return Envelopes(
        node_x=br.node_x,
        node_y=br.node_y,
        extremes=extremes,
        theta_deg=model.theta_deg,
        mn_max=np.asarray(mn_max, dtype=float),
        mn_min=np.asarray(mn_min, dtype=float),
        mnt_max=np.asarray(mnt_max, dtype=float),
        mnt_min=np.asarray(mnt_min, dtype=float),
        wood_armer=design,
    )


def static_positions(model: Model) -> np.ndarray:
    """Front-axle positions of the static analysis (m): on the bridge until the last axle leaves."""
    end = model.system.bridge.length + model.vehicle.length
    n = int(np.ceil(end / model.solver.static_step)) + 1
    return np.linspace(0.0, end, n)


def static_wheel_positions(model: Model) -> np.ndarray:
    """Wheel positions (n_pos, n_w) (m) of the static analysis of vehicles at their own speeds:
    the event moving as it would cross, each wheel at its own speed from the first vehicle's
    front axle at 0, until the last wheel leaves, the fastest moving ``static_step`` at most.

    Raises
    ------
    ValueError
        A vehicle without its own speed (its static would depend on the crossing's speed).
    """
    v = model.vehicle.wheel_speed
    if v is None or np.any(np.isnan(v)):
        raise ValueError("the static of vehicles at their own speeds needs every one's speed")
    # the record is the first wheel's travel s; wheel w travels s v_w / v_0
    ratio, wheel_x = v / v[0], model.vehicle.wheel_x
    end = float(np.max((model.system.bridge.length + wheel_x) / ratio))
    n = int(np.ceil(end * ratio.max() / model.solver.static_step)) + 1
    return np.linspace(0.0, end, n)[:, None] * ratio[None, :] - wheel_x[None, :]


def static_envelopes(model: Model, path_offset: float) -> Envelopes:
    """Static ('static' in the study) envelopes for the truck on a path (m from centreline)."""
    positions = (static_positions(model) if model.vehicle.wheel_speed is None
                 else static_wheel_positions(model))
    out = static_response(model.system, model.vehicle, model.y_centre(path_offset), positions)
    return envelopes_from_outputs(model, out)


def random_road(vehicle: Vehicle, bridge_length: float, road: RoadParams,
                rng: np.random.Generator, run_out: float = 0.0):
    """The random road under both wheel tracks of a crossing, from ``rng`` only.

    It covers every wheel from the start of the approach until the last axle is ``run_out`` m
    (the free-vibration distance, speed x ``solver.free_vibration``) past the bridge. The two
    tracks are the vehicle's ``track_spacing()`` apart (for ``road.track_coherence``).
    """
    x_start = -(road.approach + vehicle.length) - ROAD_MARGIN
    x_end = bridge_length + vehicle.length + run_out + ROAD_MARGIN
    if vehicle.track_y is not None:  # an event of several vehicles: a profile per track
        return traffic_profile(rng, road, x_start, x_end, vehicle.track_y)
    return iso8608_profile(rng, road, x_start, x_end, n_tracks=2,
                           track_spacing=vehicle.track_spacing())


def road_for(model: Model, road: RoadParams, rng: np.random.Generator, speed: float = 0.0):
    """The random road for a crossing of ``model`` at ``speed`` (m/s), see :func:`random_road`.

    The road runs on past the bridge for the free vibration, ``speed * free_vibration`` m.
    """
    run_out = speed * model.solver.free_vibration
    vehicle, length = model.vehicle, model.system.bridge.length
    if vehicle.wheel_speed is not None:  # the road under the wheel that goes furthest
        end = model.solver.dt * (record_steps(vehicle, length, speed, model.solver.dt,
                                              road.approach, model.solver.free_vibration) - 1)
        last = np.max(-road.approach + wheel_speeds(vehicle, speed) * end - vehicle.wheel_x)
        run_out = max(run_out, float(last) - length - vehicle.length)
    return random_road(vehicle, length, road, rng, run_out)


def crossing_response(
    model: Model, path_offset: float, speed: float, road: RoadParams, rng: np.random.Generator
) -> tuple[Response, int]:
    """Integrate one crossing; returns the response and the number of steps."""
    profile = road_for(model, road, rng, speed)
    kin = kinematics(
        model.vehicle,
        model.system.bridge.length,
        model.y_centre(path_offset),
        speed,
        model.solver.dt,
        road.approach,
        profile,
        model.solver.free_vibration,
    )
    if model.solver.method == "modal":
        resp = solve_modal(model.system, model.vehicle, kin, model.scheme)
    else:
        resp = solve_uncoupled(
            model.system,
            model.vehicle,
            kin,
            model.scheme,
            model.solver.tolerance,
            model.solver.max_iterations,
        )
    return resp, kin.t.size


def crossing_envelopes(
    model: Model, path_offset: float, speed: float, road: RoadParams, rng: np.random.Generator
) -> tuple[Envelopes, CrossingInfo]:
    """Total (static + dynamic) envelopes of one crossing at ``speed`` (m/s) on a random road.

    Raises
    ------
    ContactLossError
        If a tyre force turns negative and ``solver.contact_loss == 'error'``.
    """
    resp, n_steps = crossing_response(model, path_offset, speed, road, rng)
    info = CrossingInfo(
        contact_loss=resp.contact_loss,
        min_tyre_force=resp.min_tyre_force,
        max_iterations_used=int(resp.iterations.max(initial=1)),
        converged=resp.converged,
        n_steps=n_steps,
    )
    if info.contact_loss and model.solver.contact_loss == "error":
        raise ContactLossError(
            f"wheel contact lost: minimum tyre force {info.min_tyre_force:.0f} N < 0"
        )
    # the response is this call's own: its histories become kN m/m in place (the same values
    # as a divided copy, without a second array of the crossing's size)
    moments = np.divide(resp.outputs, 1e3, out=resp.outputs)
    return _envelopes_of_moments(model, moments), info
