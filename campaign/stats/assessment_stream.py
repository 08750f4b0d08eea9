"""The assessment of a scenario, streamed over the blocks of its crossings: the
``assessment`` and ``assessment_crossings`` tables of ``stats/``.

The statistics of a scenario (:mod:`campaign.stats.scenario_stream`) hand every block of
crossings to an :class:`AssessmentReduction`, which keeps only

- for every node, plane and face the largest few total moments, as many as the ``quantile``
  over the scenario's crossings needs (:func:`~campaign.analysis.rating.
  upper_quantile_keep`: 6 of 100 at 0.95), so the characteristic total moment is exact and the
  memory is a few (planes, nodes) arrays whatever the seeds;
- per crossing its smallest unfactored margin over the deck, the planes and the faces, and
  where it is.

The permanent-load moments come from one static solve of each static's own bridge
(:mod:`campaign.physics.bridges.permanent_loads`, cached), so a swept or random bridge has its
own. The node rows (``assessment``) need one static shared by the scenario's crossings; a
scenario whose crossings carry their own statics (random bridge or vehicle) has its crossings'
margins only.
Plates are assessed on the stored planes (m_n); a beam on its moment (theta 0, the one plane).
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from campaign.analysis.cube import Cube, Scenario
from campaign.analysis.extreme_values import _interval, resamples
from campaign.analysis.rating import (
    FACE_SIGN,
    FACES,
    RF_ACTIONS,
    design_permanent,
    factor_set,
    fold_largest,
    margins,
    plane_capacity,
    rating_factor,
    upper_quantile_keep,
)
from campaign.config.assessment_block import AssessmentConfig, parse_assessment
from campaign.errors import ReportError
from campaign.physics.bridges.permanent_loads import permanent_moments
from campaign.physics.moments.capacity import LayerSection, layer_problem, layer_sections
from campaign.physics.moments.planes import plane_moments
from campaign.physics.params import BeamParams, PlateParams
from campaign.stats.assessment_rows import exceedance_rows, figure_rows, governing_rows
from campaign.stats.folder import SpoolWriter
from campaign.stats.layer_process import layer_moments
from campaign.stats.store_reader import LEAN, done_records_of

TABLES = ("assessment", "assessment_crossings", "assessment_governing",
          "assessment_exceedance", "assessment_figures")
"""The tables this module writes to ``stats/``."""
COLUMNS = {"bottom": ("mn_max", "mx_max"), "top": ("mn_min", "mx_min")}
"""Per face: the plane column (plates) and the envelope column (beams) read."""
FAMILY = {"plane": {"bottom": "mn_sag", "top": "mn_hog"},
          "beam": {"bottom": "mx_sag", "top": "mx_hog"}}
"""Per kind of bridge and face: the moment type whose FDAF is the campaign's allowance."""


def bridge_of(record: dict[str, Any]) -> PlateParams | BeamParams:
    """The bridge parameters a job record was run with."""
    values = {k: tuple(v) if isinstance(v, list) else v  # JSON lists are the tuples (spans)
              for k, v in record["params"]["bridge"].items() if k != "type"}
    return BeamParams(**values) if record["params"]["bridge"]["type"] == "beam" else \
        PlateParams(**values)


@functools.lru_cache(maxsize=32)
def _permanent(bridge: PlateParams | BeamParams, block: str) -> Any:
    """Permanent moments of a bridge under the block (its JSON text: hashable)."""
    a = AssessmentConfig.model_validate_json(block)
    return permanent_moments(bridge, a.surfacing, a.edge_loads.y0, a.edge_loads.y1, a.width)


_LAYERS: dict[LayerSection, float] = {}
"""Layer capacities (kN m/m) this process has had computed (:func:`prepare_capacities`)."""


def prepare_capacities(bridges: list[PlateParams | BeamParams], block: AssessmentConfig
                       ) -> None:
    """Compute, in one child process, the layer capacities of every bridge not known yet
    (:mod:`campaign.stats.layer_process`); nothing for given moments."""
    r = block.capacity.reinforcement
    if r is None:
        return
    missing = []
    for bridge in bridges:
        problem = layer_problem(r, bridge.depth)
        if problem:  # a random depth the config's check could not foresee
            raise ReportError(problem)
        missing += [s for s in layer_sections(r, bridge.depth).values() if s not in _LAYERS]
    missing = list(dict.fromkeys(missing))
    _LAYERS.update(zip(missing, layer_moments(missing), strict=True))


def layer_capacities(bridge: PlateParams | BeamParams, block: AssessmentConfig
                     ) -> dict[str, float]:
    """Capacities of the four layers (kN m/m; kN m for a beam: times its breadth)."""
    cap = block.capacity
    if cap.moments is not None:
        values = cap.moments.model_dump()
    else:
        prepare_capacities([bridge], block)
        values = {f"m{name[-1]}_{name[:-2]}": _LAYERS[section] for name, section in
                  layer_sections(cap.reinforcement, bridge.depth).items()}
    scale = block.width if isinstance(bridge, BeamParams) else 1.0
    return {k: v * scale for k, v in values.items()}


def _order(x_from: np.ndarray, y_from: np.ndarray, x_to: np.ndarray, y_to: np.ndarray
           ) -> np.ndarray:
    """Index into the first nodes of each of the second nodes (same coordinates, 1 mm)."""
    key = lambda x, y: np.round(x * 1000).astype(np.int64) * 10**9 + np.round(y * 1000)  # noqa: E731
    a, b = key(x_from, y_from), key(x_to, y_to)
    order = np.argsort(a)
    where = order[np.searchsorted(a[order], b)]
    if not np.array_equal(a[where], b):
        raise ValueError("the permanent-load mesh is not the stored one")
    return where


class _Static:
    """What the reduction needs of one static: the reserve m_n* - m_G on every plane in each
    face's sense while the crossings are reduced; the permanent, capacity and static traffic
    moments again when the tables are made (:meth:`moments`), so that the blocks of crossings
    are reduced beside one (planes, nodes) array per face."""

    def __init__(self, block: AssessmentConfig, bridge: Any, static: Cube, planes: bool):
        self.block, self.bridge = block, bridge
        self.planes, self.x, self.y = planes, static.x, static.y
        self.theta = static.theta if planes else np.array([0.0])
        self._static = {face: static.values[COLUMNS[face][0 if planes else 1]][0]
                        for face in FACES}  # views of the static cube's (T, N) values
        self.reserve = {}
        for face in FACES:
            m = self.moments(face)
            self.reserve[face] = m["cap"] - m["perm"]

    def moments(self, face: str) -> dict[str, np.ndarray]:
        """In the face's sense (kN m/m): ``dead``, ``surf`` and ``perm`` (T, N), ``cap``
        (T, 1) and ``static`` (T, N), the static's traffic moments."""
        sign = FACE_SIGN[face]
        perm = _permanent(self.bridge, self.block.model_dump_json())
        idx = _order(perm.x, perm.y, self.x, self.y)
        out = {}
        for name, group in (("dead", perm.dead), ("surf", perm.surfacing)):
            mn, _ = plane_moments(*(group[k][idx] for k in ("mx", "my", "mxy")), self.theta)
            out[name] = sign * mn
        caps = layer_capacities(self.bridge, self.block)
        out["cap"] = plane_capacity(caps[f"mx_{face}"], caps[f"my_{face}"], self.theta)[:, None]
        out["perm"] = out["dead"] + out["surf"]
        out["static"] = sign * self._static[face]
        return out


class AssessmentReduction:
    """What the assessment keeps of a scenario's crossings (see the module docstring).

    Parameters
    ----------
    block : AssessmentConfig
    bridges : dict
        The bridge of each static, by job id.
    n_crossings : int
        Crossings of the whole scenario (a part of it reduces fewer).
    lean : bool
        The store keeps lean planes: the nodes and planes where a crossing's value is not
        stored are tracked, and their characteristic total is NaN.
    """

    def __init__(self, block: AssessmentConfig, bridges: dict[str, Any], n_crossings: int,
                 lean: bool = False):
        self.block, self.bridges, self.lean = block, bridges, lean
        self.keep = upper_quantile_keep(n_crossings, block.quantile)
        self.n_crossings = n_crossings
        self.current: _Static | None = None
        self.shared: _Static | None = None
        self.n_statics = 0
        self.top: dict[str, np.ndarray] = {}
        self.unknown: dict[str, np.ndarray] = {}  # (T, N): some crossing's value not stored
        self.crossings: list[pd.DataFrame] = []
        self.scratch = MarginScratch()

    def start(self, static_id: str, static_env: Cube, static_planes: Cube | None) -> None:
        """The static the next blocks of crossings are compared with."""
        bridge = self.bridges[static_id]
        planes = static_planes is not None
        self.current = _Static(self.block, bridge, static_planes if planes else static_env,
                               planes)
        self.n_statics += 1
        self.shared = self.current if self.n_statics == 1 else None
        if self.shared is None:  # crossings of their own bridges: margins only
            self.top, self.unknown = {}, {}

    def add(self, sc: Scenario) -> None:
        """Reduce one block of crossings (of the static of the last :meth:`start`)."""
        s = self.current
        planes = sc.total_planes is not None
        cube = sc.total_planes if planes else sc.total_env
        n_j = len(cube.meta)
        best = np.full(n_j, np.inf)
        where = np.zeros((n_j, 3))
        face_of = np.zeros(n_j, dtype=int)
        for f, face in enumerate(FACES):
            values = cube.values[COLUMNS[face][0 if planes else 1]]
            sign = FACE_SIGN[face]
            if self.shared is not None:
                # the stored moments are float32: kept as float32, exact and half the size
                self._fold_top(face, values, sign, np.float32)
                if self.lean:  # a full store stores every value
                    self._note_unknown(face, ~np.isfinite(values).all(axis=0))
            low, arg = _smallest_margins(s.reserve[face], values, sign, self.scratch)
            better = low < best
            ti, ni = np.unravel_index(arg, values.shape[1:])
            best = np.where(better, low, best)
            face_of = np.where(better, f, face_of)
            where = np.where(better[:, None],
                             np.stack([cube.x[ni], cube.y[ni], s.theta[ti]], axis=1), where)
        self.crossings.append(pd.DataFrame({
            "job_id": cube.meta["job_id"].to_numpy(), "seed": cube.meta["seed"].to_numpy(),
            "margin": best, "x": where[:, 0], "y": where[:, 1], "theta": where[:, 2],
            "face": np.array(FACES)[face_of]}))

    def _fold_top(self, face: str, total: np.ndarray, sign: float = 1.0,
                  dtype: type | None = None) -> None:
        """Keep the ``keep`` largest of ``sign`` x the total moments of every node and plane
        (:func:`~campaign.analysis.rating.fold_largest`)."""
        self.top[face] = fold_largest(self.top.get(face), total, self.keep, sign, dtype)

    def _note_unknown(self, face: str, unknown: np.ndarray) -> None:
        """Mark the nodes and planes where a crossing's total moment is not stored (a lean
        store keeps a crossing's value on a plane only at the deck's largest)."""
        have = self.unknown.get(face)
        self.unknown[face] = unknown if have is None else have | unknown

    def extend(self, later: AssessmentReduction) -> None:
        """Take the reductions of the crossings that follow (a scenario's next part)."""
        for face, top in later.top.items():
            self._fold_top(face, top)
        for face, unknown in later.unknown.items():
            self._note_unknown(face, unknown)
        self.crossings += later.crossings
        self.shared = self.shared if later.shared is None else self.shared or later.shared

    def characteristic(self, face: str) -> np.ndarray:
        """The ``quantile`` (numpy's linear) of the total moments over the crossings (T, N);
        NaN where a crossing's value is not stored (the quantile is unknown there)."""
        kept = np.sort(self.top[face], axis=0)
        h = (self.n_crossings - 1) * self.block.quantile
        frac = h - np.floor(h)
        upper = kept[1] if len(kept) > 1 else kept[0]
        with np.errstate(invalid="ignore"):  # the unknown ones: inf - inf
            value = kept[0] + frac * (upper - kept[0])
        unknown = self.unknown.get(face)
        return value if unknown is None else np.where(unknown, np.nan, value)

    def tables(self, keys: dict[str, Any], factors: pd.DataFrame, n_boot: int, seed: int,
               spool: Path | None = None) -> dict[str, pd.DataFrame | Path | None]:
        """The scenario's ``assessment`` rows (one static shared) and crossing rows; the
        per-row moments and rating factors in float32, as the stored planes. With ``spool``
        (a directory) the ``assessment`` rows are written there one face at a time and the
        file is given instead of a frame: the rows of both faces are never held at once."""
        cross = pd.concat(self.crossings, ignore_index=True) if self.crossings else None
        out: dict[str, pd.DataFrame | Path | None] = {
            "assessment_crossings": None if cross is None else pd.DataFrame(
                {**_key_columns(keys, len(cross)), **{c: cross[c] for c in cross.columns}}),
            "assessment_exceedance": None if cross is None else exceedance_rows(
                keys, cross["margin"].to_numpy(float), self.block.crossings)}
        s = self.shared
        if s is None or not self.top:
            return {**out, "assessment": None, "assessment_governing": None,
                    "assessment_figures": None}
        kind = "plane" if s.planes else "beam"
        fdaf = {face: self._fdaf(factors, FAMILY[kind][face], n_boot, seed) for face in FACES}
        faces = (self._face_frame(keys, face, fdaf[face]) for face in FACES)
        kept: dict[str, list[np.ndarray]] = {}  # what the small tables read, of both faces
        frames = []
        with SpoolWriter(spool, "assessment") as writer:
            for frame in faces:
                for name in SMALL_COLUMNS:
                    kept.setdefault(name, []).append(frame[name].to_numpy())
                if writer.path is None:
                    frames.append(frame)
                else:
                    writer.write(frame)
                del frame
        rows = {k: np.concatenate(v) for k, v in kept.items()}
        gov = governing_rows(keys, rows)
        table = writer.path if writer.path is not None else pd.concat(frames, ignore_index=True)
        return {**out, "assessment": table, "assessment_governing": gov,
                "assessment_figures": figure_rows(keys, rows, gov, s.x.size)}

    def _face_frame(self, keys: dict[str, Any], face: str, fdaf: tuple[float, float]
                    ) -> pd.DataFrame:
        """The ``assessment`` rows of one face (theta-major over the nodes)."""
        s, f = self.shared, factor_set(self.block.factors)
        n_t, n_n = s.theta.size, s.x.size
        n = n_t * n_n
        m = s.moments(face)
        dead, surf, static = m["dead"], m["surf"], m["static"]
        design = design_permanent(dead, surf, f)
        char = self.characteristic(face)
        cap = np.broadcast_to(m["cap"], static.shape)
        rows = {"x": np.tile(s.x, n_t), "y": np.tile(s.y, n_t),
                "theta": np.repeat(s.theta, n_n).astype(np.int16),
                "face": pd.array(np.full(n, face, dtype=object), dtype="str"),
                "m_dead": dead, "m_surfacing": surf, "m_permanent": m["perm"],
                "m_permanent_design": design, "m_traffic_static": static,
                "gamma_traffic": np.full(n, f.traffic),
                "allowance_code": np.full(n, self.block.code_factor),
                "allowance_campaign": np.full(n, fdaf[0]),
                "allowance_campaign_high": np.full(n, fdaf[1]),
                "m_total_char": char, "capacity": cap}
        for name, action in (("rf_code", static * self.block.code_factor),
                             ("rf_campaign", static * fdaf[0]),
                             ("rf_campaign_low", static * fdaf[1]), ("rf_total", char)):
            rows[name] = rating_factor(cap, design, f.traffic * action)
        columns = {k: np.asarray(v).ravel().astype(np.float32) if k in FLOAT32 else
                   v if k == "face" else np.asarray(v).ravel() for k, v in rows.items()}
        return pd.DataFrame({**_key_columns(keys, n), **columns}, copy=False)

    def _fdaf(self, factors: pd.DataFrame, moment: str, n_boot: int,
              seed: int) -> tuple[float, float]:
        """The ``quantile`` of the FDAF of ``moment`` over the crossings (over all planes)
        and the upper bound of its bootstrap percentile interval."""
        rows = factors[(factors["moment"] == moment) & factors["theta"].isna()]
        sample = rows["fdaf"].to_numpy(float)
        sample = sample[np.isfinite(sample)]
        if sample.size == 0:
            return np.nan, np.nan
        q = self.block.quantile
        value = float(np.quantile(sample, q))
        if sample.size < 2:
            return value, np.nan
        boot = np.quantile(resamples(sample, n_boot, seed), q, axis=1)
        return value, float(_interval(boot, 0.95)[1])


class MarginScratch:
    """The (planes, nodes) buffers :func:`_smallest_margins` forms one crossing's margins in,
    allocated once per reduction: the blocks of crossings reuse them instead of allocating
    scratch between the statistics' own arrays."""

    def __init__(self) -> None:
        self.buffers: tuple[np.ndarray, np.ndarray] | None = None

    def __getstate__(self) -> dict:
        return {"buffers": None}  # a spooled part's reduction travels without its scratch

    def get(self, shape: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
        """The traffic moment and the margin buffers (float64)."""
        if self.buffers is None or self.buffers[0].shape != shape:
            self.buffers = (np.empty(shape), np.empty(shape))
        return self.buffers


def _smallest_margins(reserve: np.ndarray, total: np.ndarray, sign: float,
                      scratch: MarginScratch) -> tuple[np.ndarray, np.ndarray]:
    """Each crossing's smallest margin (m_n* - m_G) / m_Q over planes and nodes and its flat
    index (:func:`~campaign.analysis.rating.margins`), one crossing at a time in ``scratch``.

    Parameters
    ----------
    reserve : ndarray (T, N)
        m_n* - m_G in the face's sense.
    total : ndarray (J, T, N)
        The crossings' total moments, signed (sagging positive).
    sign : float
        The face's sense (+1 sagging, -1 hogging): m_Q = sign x total.
    scratch : MarginScratch
    """
    traffic, margin = scratch.get(reserve.shape)
    low = np.empty(len(total))
    arg = np.empty(len(total), dtype=np.int64)
    for j, crossing in enumerate(total):
        margins(reserve, 0.0, np.multiply(crossing, sign, out=traffic), out=margin)
        arg[j] = margin.argmin()
        low[j] = margin.flat[arg[j]]
    return low, arg


SMALL_COLUMNS = ("x", "y", "theta", "face", "allowance_campaign", "rf_campaign_low",
                 *RF_ACTIONS)
"""The ``assessment`` columns the governing and figure rows read (:mod:`.assessment_rows`)."""

FLOAT32 = ("m_dead", "m_surfacing", "m_permanent", "m_permanent_design", "m_traffic_static",
           "m_total_char", "capacity", "rf_code", "rf_campaign", "rf_campaign_low", "rf_total")
"""Per-row columns of ``assessment`` kept in float32 (the stored planes' precision)."""


def _key_columns(keys: dict[str, Any], n: int) -> dict[str, pd.Series]:
    """The scenario's key columns, ``n`` rows, each with its value's dtype."""
    return {k: pd.Series([v]).repeat(n).reset_index(drop=True) for k, v in keys.items()}


def reduction_for(st: Any, static_ids: list[str], n_crossings: int,
                  layers: dict[LayerSection, float]) -> AssessmentReduction | None:
    """The reduction of a store (:class:`~campaign.store.store.Store`) whose config has an
    ``assessment`` block, for a scenario of these statics and ``n_crossings`` crossings (else
    None); the capacities of its statics' bridges not among ``layers`` (kN m/m) are computed
    at once."""
    meta = st.meta() if st.exists() else {}  # a worker without the store fails on its reads
    block = parse_assessment(meta.get("config", {}).get("assessment"))
    if block is None:
        return None
    bridges = {i: bridge_of(r) for i, r in done_records_of(st, static_ids).items()}
    _LAYERS.update(layers)
    prepare_capacities(list(bridges.values()), block)
    return AssessmentReduction(block, bridges, n_crossings, st.planes_mode() == LEAN)
