"""The statistics of one scenario, streamed over blocks of its crossings.

A scenario's crossings are read a block at a time (``CHUNK_VALUES`` values of each column: a
few dozen plane files), each block is reduced against the scenario's static job, and only the
reductions are kept: the per-crossing factor rows, the per-node DAF of every crossing and the
running envelopes over seeds. Memory never grows with the number of scenarios. With a spool
directory (the statistics of ``campaign report``) the factor rows and DAF go to files as they
are made and come back a piece or a moment type at a time (:mod:`campaign.stats.factor_spill`):
a worker then holds, per seed of its scenario, one piece's value columns and one moment type's
DAF (about 8 kB a seed); without one they are held in memory (about 0.2 MB a seed).
:func:`scenario_tables` is a plain function of the store's path and the scenario's job rows,
so it runs as well on a Dask worker that sees the store's file system.
"""

from __future__ import annotations

import uuid
from collections.abc import Iterator
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from campaign.analysis.amplification import DAF_REL_TOL
from campaign.analysis.critical import critical_rows
from campaign.analysis.cube import (
    Cube,
    Scenario,
    concat_frames,
    job_cube,
    magnitudes,
)
from campaign.analysis.design import design_columns, design_rows, is_upper, over_seeds
from campaign.analysis.extreme_values import extreme_value_table
from campaign.analysis.factors import (
    FactorRows,
    node_daf_arrays,
    scenario_factors,
    theta_envelope,
)
from campaign.analysis.statistics import (
    BOOT_SEED,
    N_BOOT,
    grouped_statistics,
    row_statistics,
)
from campaign.columns import (
    PLANE_MOMENTS,
    scenario_columns,
)
from campaign.errors import ReportError
from campaign.processes import freed_pages_reused, give_back
from campaign.stats.factor_spill import ArrayLists, ArraySpill, FactorSpill, factor_tables
from campaign.stats.lean_cubes import without_daf_max
from campaign.stats.scenario_jobs import ScenarioJobs
from campaign.stats.store_reader import LEAN, Store, read_cube, value_columns

CHUNK_VALUES = 1 << 19
"""Values of one column held per block of crossings (512 Ki: 4 MB in float64, 8 crossings of
the study's planes). Twice as many save about 2 % of the statistics' time and cost about 40 MB
per worker."""


@dataclass(frozen=True)
class StatsParams:
    """Parameters of the statistics (see :func:`campaign.stats.stats_tables.compute_stats`)."""

    rel_tol: float = DAF_REL_TOL
    n_boot: int = N_BOOT
    seed: int = BOOT_SEED
    design_quantile: float | None = None

    def __post_init__(self) -> None:
        q = self.design_quantile
        if q is not None and not 0.0 < q <= 1.0:
            raise ReportError(f"design quantile: must be in (0, 1] (got {q})")
        if self.n_boot < 1:
            raise ReportError(f"n_boot: must be >= 1 (got {self.n_boot})")

    def as_dict(self) -> dict[str, Any]:
        """The parameters as the manifest records them."""
        return asdict(self)


def _cube(st: Store, table: str, jobs: pd.DataFrame, columns: list[str] | None = None) -> Cube:
    """A cube that must exist (envelopes of finished jobs); default columns
    :func:`~campaign.stats.store_reader.value_columns`."""
    cube = read_cube(st, table, jobs, value_columns(table) if columns is None else columns)
    if cube is None:
        raise ReportError(f"{st.root}: the {table} of job(s) {', '.join(jobs['job_id'][:3])} "
                          "cannot be read (a Dask worker needs the store on a file system it "
                          "shares with the client)")
    return cube


def _blocks(jobs: pd.DataFrame, rows_per_job: int) -> Iterator[pd.DataFrame]:
    """Consecutive blocks of job rows holding about ``CHUNK_VALUES`` rows of one table."""
    size = max(1, CHUNK_VALUES // max(1, rows_per_job))
    for start in range(0, len(jobs), size):
        yield jobs.iloc[start : start + size]


class _Reductions:
    """What is kept of a scenario's blocks of crossings (see the module docstring); the factor
    rows in ``spill``'s files when given, else in memory."""

    def __init__(self, params: StatsParams, lean: bool = False, spill: FactorSpill | None = None):
        self.params = params
        self.lean = lean  # a lean store: no per-node plane quantities (campaign.store.lean)
        self.spill = spill
        self.factors: list[list[FactorRows]] = []
        self.daf: ArrayLists | ArraySpill = (
            ArrayLists() if spill is None else ArraySpill(spill.directory))
        self.env: dict[str, list[np.ndarray]] = {}
        self.planes: dict[str, np.ndarray] = {}
        self.grid: Cube | None = None
        self.static_env: Cube | None = None  # the envelopes of the (last) static
        self.assessment: Any = None  # an AssessmentReduction, with an ``assessment`` block

    def extend(self, later: _Reductions) -> None:
        """Take the reductions of the crossings that follow these (a scenario's next part):
        the same as reducing all of them block by block, in job order."""
        if self.spill is not None and later.spill is not None:
            self.spill.extend(later.spill)
        self.factors = later.factors if not self.factors else [
            have + more for have, more in zip(self.factors, later.factors, strict=True)]
        self.daf.extend(later.daf)
        for k, v in later.env.items():
            self.env.setdefault(k, []).extend(v)
        for c, block in later.planes.items():
            self._fold_plane(c, block)
        self.grid = later.grid if later.grid is not None else self.grid
        self.static_env = later.static_env if later.static_env is not None else self.static_env
        if self.assessment is not None and later.assessment is not None:
            self.assessment.extend(later.assessment)

    def add(self, sc: Scenario) -> None:
        """Reduce one block of crossings."""
        if self.assessment is not None:  # first: its scratch before the factors' temporaries
            self.assessment.add(sc)
        tol = self.params.rel_tol
        planes = None  # the plane magnitudes, formed once for the factors and the node DAF
        if sc.total_planes is not None:
            mags = magnitudes(sc.static_planes, sc.total_planes, PLANE_MOMENTS)
            planes = mags, theta_envelope(mags)
        blocks = scenario_factors(sc, tol, planes)
        if self.lean:
            blocks = [without_daf_max(f) for f in blocks]
        if self.spill is not None:
            self.spill.add(blocks)
        else:
            self.factors = [[f] for f in blocks] if not self.factors else [
                have + [f] for have, f in zip(self.factors, blocks, strict=True)]
        arrays = node_daf_arrays(sc.static_env, sc.total_env, tol, False)
        if planes is not None and not self.lean:
            arrays.update(node_daf_arrays(sc.static_planes, sc.total_planes, tol, True,
                                          planes[1]))
            del planes, mags  # the negated copies go before the envelopes over seeds
            self._envelope_planes(sc.total_planes)
        for m, (_, _, daf, _) in arrays.items():
            self.daf.append(m, daf[:, 0])
        keep_all = self.params.design_quantile is not None  # a quantile needs every seed
        for c, a in design_columns(sc.total_env).items():
            kept = a if keep_all else over_seeds(a, is_upper(c), None)[None]
            self.env.setdefault(c, []).append(kept)

    def _envelope_planes(self, planes: Cube) -> None:
        """Running envelope over seeds of the plane columns (the design planes); ``grid``
        keeps the cube's orientations and nodes, not its values."""
        self.grid = replace(planes, values={})
        if self.params.design_quantile is not None:
            return
        for c, _ in PLANE_MOMENTS.values():
            self._fold_plane(c, over_seeds(planes.values[c], c.endswith("max"), None))

    def _fold_plane(self, c: str, block: np.ndarray) -> None:
        """Fold a block's envelope over seeds of plane column ``c`` into the running one."""
        have = self.planes.get(c)
        pick = np.maximum if c.endswith("max") else np.minimum
        self.planes[c] = block if have is None else pick(have, block)

    def factor_pieces(self) -> Iterator[list[FactorRows]]:
        """Each factor piece's rows over the scenario's blocks, in the order of the
        all-in-memory computation (once: each is let go as it is given)."""
        if self.spill is not None:
            yield from self.spill.pieces()
        pieces, self.factors = self.factors, []
        while pieces:
            yield pieces.pop(0)

    def env_over_seeds(self) -> dict[str, np.ndarray]:
        """Design envelope columns over all seeds (or their quantile)."""
        q = self.params.design_quantile
        return {c: over_seeds(np.concatenate(v), is_upper(c), q) for c, v in self.env.items()}


def _planes_quantile(st: Store, totals: pd.DataFrame, q: float) -> dict[str, np.ndarray]:
    """The design quantile over seeds of each plane column, one column read at a time."""
    out = {}
    for c, _ in PLANE_MOMENTS.values():
        cube = _cube(st, "planes", totals, [c])
        out[c] = over_seeds(cube.values[c], c.endswith("max"), q)
    return out


def _node_summary(keys: dict, grid: Cube, daf: ArrayLists | ArraySpill,
                  p: StatsParams) -> pd.DataFrame:
    """Statistics over seeds of the DAF at every node, per moment type (sorted)."""
    out = []
    n_n = grid.x.size
    for m in sorted(daf):
        values = np.concatenate(daf.pop(m))  # (J, N); each moment's blocks let go once joined
        if np.isfinite(values).all():  # every node has every seed: one block of rows
            st = row_statistics(values.T, p.n_boot, p.seed)
        else:
            codes = np.repeat(np.arange(n_n), values.shape[0])
            st = grouped_statistics(values.T.ravel(), codes, n_n, p.n_boot, p.seed)
        del values
        out.append(pd.DataFrame({**{k: [v] * n_n for k, v in keys.items()}, "moment": m,
                                 "x": grid.x, "y": grid.y, "quantity": "daf", **st}))
    return concat_frames(out)


def scenario_tables(root: str, sj: ScenarioJobs, params: StatsParams,
                    layers: dict | None = None, spool: str | None = None
                    ) -> dict[str, pd.DataFrame | Path]:
    """The statistics tables of one scenario (``critical`` excepted: it is per static job).

    Memory is bounded per scenario: the crossings are read a block at a time against their
    static (one static cube at a time: the shared one, or each crossing's own).

    Parameters
    ----------
    root : str
        Store directory (read only).
    sj : ScenarioJobs
    params : StatsParams
    layers : dict, optional
        Layer capacities already computed (kN m/m, by
        :class:`~campaign.physics.moments.capacity.LayerSection`) for the assessment.
    spool : str, optional
        A directory the factor rows are spilled to (:class:`FactorSpill`) and the ``factors``
        table is written to, a piece at a time (its file in place of the frame).

    Returns
    -------
    dict of DataFrame (``factors``: or its Parquet file)
        ``factors``, ``summary``, ``node_summary``, ``design``, ``design_critical`` (plates),
        ``extremes`` and the assessment's, with the columns of
        :class:`campaign.stats.stats_tables.StatsTables`.
    """
    red = scenario_reductions(root, sj, params, layers, spool)
    return reduced_tables(root, sj, red, spool)


def scenario_reductions(root: str, sj: ScenarioJobs, params: StatsParams,
                        layers: dict | None = None, spool: str | None = None) -> _Reductions:
    """What the tables keep of a scenario's crossings, or of a part of them
    (:func:`~campaign.stats.scenario_jobs.split_scenario`), read a block at a time
    (``layers``, ``spool``: as for :func:`scenario_tables`)."""
    st = Store(root)
    if not st.exists():  # e.g. a Dask worker that cannot see the store
        raise ReportError(f"{st.root}: the store cannot be read (a Dask worker needs the store "
                          "on a file system it shares with the client)")
    red = _Reductions(params, st.planes_mode() == LEAN,
                      None if spool is None else FactorSpill(spool))
    # the assessment's models (scipy, the capacity library) import where the statistics run
    from campaign.stats.assessment_stream import reduction_for

    red.assessment = reduction_for(st, list(sj.static["job_id"]), sj.whole or len(sj.totals),
                                   layers or {})
    with freed_pages_reused():  # the blocks reuse each other's pages
        if sj.own_statics():
            _reduce_own_statics(st, sj, red)
            return red
        for static, totals in sj.pairs():  # one static (shared) or one per crossing (its own)
            s_env = _cube(st, "envelopes", static)
            s_pl = read_cube(st, "planes", static, value_columns("planes"))
            _start(red, static["job_id"].iloc[0], s_env, s_pl)
            rows = s_env.x.size if s_pl is None else s_pl.theta.size * s_pl.x.size
            for block in _blocks(totals, rows):
                t_env = _cube(st, "envelopes", block)
                t_pl = None if s_pl is None else _cube(st, "planes", block)
                red.add(Scenario(s_env, t_env, s_pl, t_pl))
                del t_env, t_pl
                give_back(heap=False)  # Arrow's pool; the heap's pages are reused
            red.static_env = s_env
    return red


def _start(red: _Reductions, static_id: str, s_env: Cube, s_pl: Cube | None) -> None:
    """Tell the assessment (if any) the static the next crossings are compared with."""
    if red.assessment is not None:
        red.assessment.start(static_id, s_env, s_pl)


def _reduce_own_statics(st: Store, sj: ScenarioJobs, red: _Reductions) -> None:
    """Reduce crossings that each carry their own static (:meth:`ScenarioJobs.own_statics`) a
    block of crossings at a time: one read per table and block for their statics and one for
    their totals (the grid decoded once per block), then each crossing against its own static,
    in job order, as :meth:`ScenarioJobs.pairs` pairs them, so the reductions are those of one
    crossing per block.

    A block holds about ``CHUNK_VALUES`` values of one column over its statics and totals
    together; the first block (one crossing) gives the size of a crossing's rows."""
    start, size = 0, 1
    while start < len(sj.totals):
        static, totals = (f.iloc[start : start + size] for f in (sj.static, sj.totals))
        cubes = _own_block(st, static, totals)
        for i, job_id in enumerate(totals["job_id"]):
            s_env, t_env, s_pl, t_pl = (None if c is None else job_cube(c, i) for c in cubes)
            _start(red, job_id, s_env, s_pl)
            red.add(Scenario(s_env, t_env, s_pl, t_pl))
            red.static_env = s_env
        rows = cubes[0].x.size if cubes[2] is None else cubes[2].theta.size * cubes[2].x.size
        del cubes
        give_back(heap=False)  # Arrow's pool; the heap's pages are reused
        start, size = start + len(totals), max(1, CHUNK_VALUES // (2 * rows))


def _own_block(st: Store, static: pd.DataFrame, totals: pd.DataFrame) -> list[Cube | None]:
    """Cubes of a block of crossings with their own statics: static envelopes, total
    envelopes, static planes and total planes (the planes None if the statics have none)."""
    cubes: list[Cube | None] = [_cube(st, "envelopes", static), _cube(st, "envelopes", totals)]
    s_pl = read_cube(st, "planes", static, value_columns("planes"))
    return cubes + ([None, None] if s_pl is None else [s_pl, _cube(st, "planes", totals)])


def reduced_tables(root: str, sj: ScenarioJobs, red: _Reductions, spool: str | None = None
                   ) -> dict[str, pd.DataFrame | Path]:
    """The tables of :func:`scenario_tables` from the reductions of all of ``sj``'s crossings
    (one :func:`scenario_reductions`, or its parts' :meth:`_Reductions.extend`-ed in order;
    ``spool``: where the ``factors`` table is written)."""
    out = None if spool is None else Path(spool) / f"{uuid.uuid4().hex}.factors.parquet"
    try:
        return _finish(Store(root), sj, red, red.static_env, out)
    finally:
        del red
        give_back()


def _finish(st: Store, sj: ScenarioJobs, red: _Reductions, s_env: Cube, factors_file: Path | None
            ) -> dict[str, pd.DataFrame | Path]:
    """The tables of a scenario from its reductions (``factors`` written to ``factors_file``
    when given, and the assessment rows beside it)."""
    p, keys = red.params, sj.keys()
    factors, summary, over = factor_tables(red.factor_pieces(), p.n_boot, p.seed, factors_file)
    scen = scenario_columns(over.columns)
    out = {"factors": factors, "summary": summary,
           "node_summary": _node_summary(keys, s_env, red.daf, p),
           "extremes": extreme_value_table(over, scen, p.n_boot, p.seed)}
    if red.assessment is not None:
        spool = None if factors_file is None else factors_file.parent
        out.update(red.assessment.tables(keys, over, p.n_boot, p.seed, spool))
    planes = None
    if red.grid is not None:
        q = p.design_quantile
        planes = red.planes if q is None else _planes_quantile(st, sj.totals, q)
        mags = {m: sign * planes[c] for m, (c, sign) in PLANE_MOMENTS.items()}
        out["design_critical"] = pd.DataFrame(critical_rows(mags, red.grid, keys))
    grid = s_env if red.grid is None else red.grid
    out["design"] = design_rows(keys, _with_nodes(grid, s_env), red.env_over_seeds(), planes)
    return out


def _with_nodes(grid: Cube, env: Cube) -> Cube:
    """``grid``'s orientations with the envelope cube's nodes."""
    return Cube(meta=env.meta, theta=grid.theta, x=env.x, y=env.y, values={})
