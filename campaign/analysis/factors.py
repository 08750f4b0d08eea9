"""Per-crossing amplification tables: FDAF, DAF at the reference node and the largest DAF per
moment type (and plane orientation), and the DAF at every node.

Per total job against the static job of the same path and bridge (``MATCH_KEYS``); 'max over
theta' (``theta`` NaN in the tables for a plane type) takes each node's envelope over all
orientations first. The critical orientations S1..T2 (:mod:`campaign.analysis.critical`) get rows
too, with the point's static value as the reference.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from campaign.analysis.amplification import DAF_REL_TOL, Amplification, amplification
from campaign.analysis.critical import critical_points
from campaign.analysis.cube import (
    Cube,
    Scenario,
    columns_with_data,
    concat_frames,
    magnitudes,
    scenario_pairs,
    scenarios,
    to_cube,
)
from campaign.columns import MOMENTS, PLANE_MOMENTS


@dataclass(frozen=True)
class FactorRows:
    """Factor rows of one moment type for a block of jobs, not yet a frame.

    Attributes
    ----------
    meta : DataFrame
        The block's jobs (key columns, ``seed``, ``job_id``), one row each.
    repeat : int
        Rows per job (orientations).
    columns : dict
        The rows' own columns in order: ``moment`` (one label) and arrays of
        ``len(meta) * repeat`` values, or of ``repeat`` values when they are the same for every
        job (per orientation: the static maxima and their nodes).
    """

    meta: pd.DataFrame
    repeat: int
    columns: dict


def _joined(pieces: list[FactorRows], name: str) -> np.ndarray | pd.api.extensions.ExtensionArray:
    """One column of the pieces' rows (the pieces' arrays of it are let go as it is made)."""
    parts = [p.columns.pop(name) for p in pieces]
    if isinstance(parts[0], str):
        sizes = [len(p.meta) * p.repeat for p in pieces]
        return pd.array(np.repeat(np.array(parts, dtype=object), sizes), dtype="str")
    return np.concatenate([np.tile(a, len(p.meta)) if a.size == p.repeat else a
                           for a, p in zip(parts, pieces, strict=True)])


def rows_frame(pieces: list[FactorRows]) -> pd.DataFrame:
    """One frame of factor rows, in the pieces' order: each job's key columns ``repeat``
    times, then the pieces' columns (built once: a frame per piece cost more than its rows).

    The pieces' columns are emptied as the frame is made, and the frame holds the joined
    arrays without a further copy, so the peak is about one frame's size.
    """
    if not pieces:
        return pd.DataFrame()
    metas = list({id(p.meta): p.meta for p in pieces}.values())
    start = dict(zip(map(id, metas), np.cumsum([0] + [len(m) for m in metas]), strict=False))
    take = np.concatenate([start[id(p.meta)] + np.repeat(np.arange(len(p.meta)), p.repeat)
                           for p in pieces])
    meta = concat_frames(metas).iloc[take].reset_index(drop=True)
    own = {name: _joined(pieces, name) for name in list(pieces[0].columns)}
    return pd.DataFrame({**{c: meta[c] for c in meta.columns}, **own}, index=meta.index,
                        copy=False)


def _factor_rows(
    cube: Cube, moment: str, theta: np.ndarray, amp: Amplification, sign: float
) -> FactorRows:
    """One row per job and orientation of an :class:`Amplification`."""
    d_ok = np.isfinite(amp.daf_max).ravel()
    return FactorRows(cube.meta, amp.total_max.shape[1], dict(
        moment=moment,
        theta=theta,
        static_max=sign * amp.static_max,
        static_x=cube.x[amp.static_arg],
        static_y=cube.y[amp.static_arg],
        total_max=sign * amp.total_max.ravel(),
        total_x=cube.x[amp.total_arg].ravel(),
        total_y=cube.y[amp.total_arg].ravel(),
        fdaf=amp.fdaf.ravel(),
        daf_ref=amp.daf_ref.ravel(),
        daf_max=amp.daf_max.ravel(),
        daf_max_x=np.where(d_ok, cube.x[amp.daf_arg].ravel(), np.nan),
        daf_max_y=np.where(d_ok, cube.y[amp.daf_arg].ravel(), np.nan),
    ))


def _point_rows(
    cube: Cube, label: str, point: tuple[int, int], static: np.ndarray, total: np.ndarray,
    sign: float, rel_tol: float,
) -> FactorRows:
    """Rows of a critical point: its static value is the reference (fdaf, daf_ref at the point)."""
    ti, ni = point
    amp = amplification(static[ti : ti + 1], total[:, ti : ti + 1], rel_tol, with_daf=False)
    ref = static[ti, ni] if static[ti, ni] > 0.0 else np.nan
    amp = replace(amp, static_max=np.array([ref]), static_arg=np.array([ni]),
                  fdaf=amp.total_max / ref, daf_ref=total[:, ti : ti + 1, ni] / ref)
    return _factor_rows(cube, label, cube.theta[ti : ti + 1], amp, sign)


Magnitudes = dict[str, tuple[np.ndarray, np.ndarray, float]]
"""Moment type -> static (T, N) and total (J, T, N) magnitudes in its sense, and its sign
(:func:`campaign.analysis.cube.magnitudes`)."""


def theta_envelope(mags: Magnitudes) -> Magnitudes:
    """Each node's envelope over all orientations of plane magnitudes (T = 1)."""
    return {m: (st.max(axis=0)[None], tt.max(axis=1)[:, None], sign)
            for m, (st, tt, sign) in mags.items()}


def scenario_factors(sc: Scenario, rel_tol: float,
                     planes: tuple[Magnitudes, Magnitudes] | None = None) -> list[FactorRows]:
    """Factor rows of one scenario: envelope types, plane types per theta and over theta, S1..T2
    (one :class:`FactorRows` each; :func:`rows_frame` makes them a frame). ``planes``: the
    plane magnitudes and their :func:`theta_envelope`, if the caller has them already."""
    out = []
    for m, (static, total, sign) in magnitudes(sc.static_env, sc.total_env, MOMENTS).items():
        amp = amplification(static, total, rel_tol, with_daf=False)
        out.append(_factor_rows(sc.total_env, m, sc.total_env.theta, amp, sign))
    if sc.static_planes is None:
        return out
    tc = sc.total_planes
    if planes is None:
        mags = magnitudes(sc.static_planes, tc, PLANE_MOMENTS)
        planes = mags, theta_envelope(mags)
    mags, over = planes
    for m, (static, total, sign) in mags.items():
        amp = amplification(static, total, rel_tol, with_daf=False)
        out.append(_factor_rows(tc, m, tc.theta, amp, sign))
        amp = amplification(*over[m][:2], rel_tol, with_daf=False)
        out.append(_factor_rows(tc, m, np.array([np.nan]), amp, sign))
    for label, m, ti, ni in critical_points({m: v[0] for m, v in mags.items()}, tc.theta):
        out.append(_point_rows(tc, label, (ti, ni), *mags[m], rel_tol))
    return out


def job_factors(
    static_env: pd.DataFrame,
    total_env: pd.DataFrame,
    static_planes: pd.DataFrame | None = None,
    total_planes: pd.DataFrame | None = None,
    rel_tol: float = DAF_REL_TOL,
) -> pd.DataFrame:
    """FDAF, DAF at the reference node and the largest DAF, per total job and moment type.

    Parameters
    ----------
    static_env, total_env : DataFrame
        Envelope rows (store columns) of the static and total jobs.
    static_planes, total_planes : DataFrame, optional
        Plane rows; add the plane types per theta and over theta, and the critical orientations
        S1..T2 (``moment`` = the label; the point's static value is the reference).
    rel_tol : float
        DAF guard (see module docstring).

    Returns
    -------
    DataFrame
        Key columns, ``seed``, ``job_id``, ``moment``, ``theta`` (NaN: envelope type or max over
        theta), ``static_max``, ``static_x``, ``static_y`` (reference node), ``total_max``,
        ``total_x``, ``total_y`` (signed kN m/m; m), ``fdaf``, ``daf_ref``, ``daf_max``,
        ``daf_max_x``, ``daf_max_y``.
    """
    pairs = scenarios(static_env, total_env, static_planes, total_planes)
    return rows_frame([f for sc in pairs for f in scenario_factors(sc, rel_tol)])


def node_daf_arrays(
    static: Cube, total: Cube, rel_tol: float, over_theta: bool,
    mags: Magnitudes | None = None,
) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray, float]]:
    """Per moment type: static (T, N), total (J, T, N) magnitudes, DAF (J, T, N), and the sign.

    ``over_theta`` (plane cubes): each node's envelope over all orientations first (T = 1).
    ``mags``: those magnitudes (enveloped over theta if asked), if the caller has them already.
    """
    if mags is None:
        kinds = MOMENTS if np.isnan(total.theta).all() else PLANE_MOMENTS
        mags = magnitudes(static, total, kinds)
        mags = theta_envelope(mags) if over_theta else mags
    return {m: (st, tt, amplification(st, tt, rel_tol).daf, sign)
            for m, (st, tt, sign) in mags.items()}


def scenario_node_daf(
    static: Cube, total: Cube, rel_tol: float, over_theta: bool
) -> list[pd.DataFrame]:
    """Long per-node DAF rows of one scenario."""
    out = []
    for m, (st, tt, daf, sign) in node_daf_arrays(static, total, rel_tol, over_theta).items():
        theta = np.array([np.nan]) if over_theta else total.theta
        _, n_t, n_n = tt.shape
        out.append(rows_frame([FactorRows(total.meta, n_t * n_n, dict(
            moment=m, theta=np.repeat(theta, n_n), x=np.tile(total.x, n_t),
            y=np.tile(total.y, n_t), static=sign * st.ravel(), total=sign * tt.ravel(),
            daf=daf.ravel(),
        ))]))
    return out


def node_daf(
    static: pd.DataFrame, total: pd.DataFrame, rel_tol: float = DAF_REL_TOL,
    over_theta: bool = False,
) -> pd.DataFrame:
    """DAF at every node of every total job, per moment type (long table).

    Parameters
    ----------
    static, total : DataFrame
        Envelope rows, or plane rows (then per theta, or over theta if ``over_theta``).
    rel_tol : float
        DAF guard.
    over_theta : bool
        Plane rows only: each node's envelope over all orientations (``theta`` NaN).

    Returns
    -------
    DataFrame
        Key columns, ``seed``, ``job_id``, ``moment``, ``theta``, ``x``, ``y``, ``static``,
        ``total`` (signed kN m/m) and ``daf``.
    """
    kinds = PLANE_MOMENTS if "theta" in static.columns else MOMENTS
    cols = columns_with_data(kinds, static)
    return concat_frames([f for base, rows in scenario_pairs(static, total)
                    for f in scenario_node_daf(to_cube(base, cols), to_cube(rows, cols), rel_tol,
                                       over_theta)])
