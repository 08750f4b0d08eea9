"""Dynamic amplification (DAF, FDAF) of the stored envelopes, statistics over seeds, design moments.

All moments in kN m/m, sagging positive; x, y in m; theta in degrees (0..179, the study's angle).

Moment types
    A *moment type* is a stored envelope column read in one sense: ``mx_sag`` (``mx_max``),
    ``mx_hog`` (``mx_min``), ``my_sag``, ``my_hog``, ``mxy_pos`` (``mxy_max``), ``mxy_neg``
    (``mxy_min``), and on every plane ``mn_sag`` (``mn_max``), ``mn_hog`` (``mn_min``),
    ``mnt_pos`` (``mnt_max``), ``mnt_neg`` (``mnt_min``). A type of negative sense is handled
    through its magnitude ``-value``, so a hogging DAF is the ratio of the two negative values.

DAF and FDAF (DESIGN.md), per total job against the static job of the same path and bridge
(``MATCH_KEYS``), per moment type and per plane orientation:
    * DAF at a node = total envelope / static envelope at that node. It is NaN (undefined) where
      the static magnitude is below ``rel_tol`` (default 1 %) of the largest static magnitude of
      that moment type (at that theta) over the deck, e.g. m_x at the supports.
    * FDAF = largest total magnitude over all nodes / static magnitude at the reference node, the
      node of the largest static magnitude. ``daf_ref`` is the DAF at that reference node, so
      ``fdaf >= daf_ref``; ``daf_max`` is the largest defined DAF over the deck.
    * 'max over theta' (``theta`` NaN in the tables for a plane type): the same with each node's
      envelope taken over all orientations first.

Critical orientations (from each static job; a definition of this project, the study's are not
in the excerpt): S1 is the (node, theta) of the largest static sagging m_n over the deck and all
orientations, S2 the largest sagging m_n on the plane orthogonal to S1's (theta + 90 degrees);
H1, H2 the same for hogging m_n (most negative). T1 is the largest positive twisting m_nt; as
m_nt(theta + 90) = -m_nt(theta), the orthogonal plane only repeats it with the other sign, so T2
is the largest twisting of either sense on the plane 45 degrees from T1's. On the study's deck
this gives S1 at 0 (m_x), S2 at 90 (m_y), H1/H2 at 45/135, T1 at 45 ((m_x - m_y)/2 at midspan)
and T2 at 90 or 0 (m_xy near the supports). Ties go to the smallest theta, then x, then y.

Statistics over the seeds of a scenario (``SCENARIO_KEYS``): count, mean, standard deviation
(ddof=1), percentiles 5/50/95 (numpy's linear interpolation), a bootstrap percentile 95 %
confidence interval of the mean (``N_BOOT`` resamples from a generator seeded by (seed, sample
size), so it is reproducible and the same sample always gets the same interval; NaN for fewer
than 2 values), and the **characteristic value = the empirical 95th percentile** (``p95``: the
value 5 % of crossings on that road exceed), with ``char_normal`` = mean + 1.645 sd beside it.
"""

from __future__ import annotations

import hashlib
import json
import os
import uuid
from collections.abc import Iterator
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow.parquet as pq

from campaign.store import Store, open_store

MOMENTS: dict[str, tuple[str, float]] = {
    "mx_sag": ("mx_max", 1.0),
    "mx_hog": ("mx_min", -1.0),
    "my_sag": ("my_max", 1.0),
    "my_hog": ("my_min", -1.0),
    "mxy_pos": ("mxy_max", 1.0),
    "mxy_neg": ("mxy_min", -1.0),
}
"""Envelope moment types: column and sense."""
PLANE_MOMENTS: dict[str, tuple[str, float]] = {
    "mn_sag": ("mn_max", 1.0),
    "mn_hog": ("mn_min", -1.0),
    "mnt_pos": ("mnt_max", 1.0),
    "mnt_neg": ("mnt_min", -1.0),
}
"""Plane moment types: column and sense."""
CRITICAL: dict[str, tuple[str, tuple[str, ...], float]] = {
    "S": ("mn_sag", ("mn_sag",), 90.0),
    "H": ("mn_hog", ("mn_hog",), 90.0),
    "T": ("mnt_pos", ("mnt_pos", "mnt_neg"), 45.0),
}
"""Critical orientations: letter -> (type of point 1, candidate types of point 2, its offset)."""
WOOD_ARMER = ("wa_mx_bottom", "wa_my_bottom", "wa_mx_top", "wa_my_top")
"""Exact Wood-Armer envelope columns, stored by crossings that computed them."""
SCENARIO_KEYS = ("path", "speed", "road_class", "damping_ratio")
MATCH_KEYS = ("path", "damping_ratio")
DAF_REL_TOL = 0.01
N_BOOT = 2000
BOOT_SEED = 0
LEVEL = 0.95
NORMAL_95 = 1.645
STATS_FORMAT = 1
STATS_DIR = "stats"
FACTOR_VALUES = ("fdaf", "daf_ref", "daf_max", "total_max")


# --- the amplification of one scenario, on arrays ---------------------------------------------


@dataclass(frozen=True, eq=False)
class Amplification:
    """DAF and FDAF of J total jobs against one static job, for one moment type.

    Magnitudes are in the moment type's sense (positive for the governing sense), kN m/m.

    Attributes
    ----------
    static_max, static_arg : ndarray (T,)
        Largest static magnitude per orientation and its node (the reference node).
    total_max, total_arg : ndarray (J, T)
        Largest total magnitude per job and orientation, and its node.
    fdaf, daf_ref : ndarray (J, T)
        FDAF, and DAF at the reference node.
    daf : ndarray (J, T, N)
        DAF at every node (NaN where undefined).
    daf_max, daf_arg : ndarray (J, T)
        Largest defined DAF and its node (NaN and 0 if none is defined).
    """

    static_max: np.ndarray
    static_arg: np.ndarray
    total_max: np.ndarray
    total_arg: np.ndarray
    fdaf: np.ndarray
    daf_ref: np.ndarray
    daf: np.ndarray
    daf_max: np.ndarray
    daf_arg: np.ndarray


def amplification(
    static: np.ndarray, total: np.ndarray, rel_tol: float = DAF_REL_TOL
) -> Amplification:
    """DAF at every node and FDAF, from magnitudes in the moment's sense.

    Parameters
    ----------
    static : ndarray (T, N)
        Static magnitudes (kN m/m) per orientation and node.
    total : ndarray (J, T, N)
        Total magnitudes (kN m/m) of J jobs.
    rel_tol : float
        A node's DAF is NaN where its static magnitude is below ``rel_tol`` times the largest one.
    """
    static, total = np.asarray(static, dtype=float), np.asarray(total, dtype=float)
    if static.ndim != 2 or total.shape[1:] != static.shape:
        raise ValueError(f"shapes static (T, N) and total (J, T, N) needed: {static.shape}, "
                         f"{total.shape}")
    s_max, s_arg = static.max(axis=-1), static.argmax(axis=-1)
    defined = s_max > 0.0
    valid = defined[:, None] & (static >= rel_tol * s_max[:, None])
    rows = np.arange(static.shape[0])
    with np.errstate(divide="ignore", invalid="ignore"):
        daf = np.where(valid, total / static, np.nan)
        fdaf = np.where(defined, total.max(axis=-1) / s_max, np.nan)
        daf_ref = np.where(defined, total[:, rows, s_arg] / s_max, np.nan)
    filled = np.where(np.isnan(daf), -np.inf, daf)
    d_arg = filled.argmax(axis=-1)
    d_max = np.take_along_axis(filled, d_arg[..., None], axis=-1)[..., 0]
    return Amplification(
        static_max=s_max,
        static_arg=s_arg,
        total_max=total.max(axis=-1),
        total_arg=total.argmax(axis=-1),
        fdaf=fdaf,
        daf_ref=daf_ref,
        daf=daf,
        daf_max=np.where(np.isfinite(d_max), d_max, np.nan),
        daf_arg=d_arg,
    )


def _angle_distance(theta: np.ndarray, ref: float) -> np.ndarray:
    """Distance between plane orientations modulo 180 degrees (0..90)."""
    d = np.mod(np.asarray(theta, dtype=float) - ref, 180.0)
    return np.minimum(d, 180.0 - d)


def critical_points(
    magnitudes: dict[str, np.ndarray], theta: np.ndarray
) -> list[tuple[str, str, int, int]]:
    """The critical orientations S1..T2 of one analysis (see the module docstring).

    Parameters
    ----------
    magnitudes : dict[str, ndarray (T, N)]
        Plane moment type -> magnitudes in its sense (kN m/m).
    theta : ndarray (T,)
        Orientations (degrees).

    Returns
    -------
    list of (label, moment type, theta index, node index)
    """
    out = []
    for letter, (first, second, offset) in CRITICAL.items():
        if not all(m in magnitudes for m in (first, *second)):
            continue
        t1, n1 = np.unravel_index(np.argmax(magnitudes[first]), magnitudes[first].shape)
        t2 = int(np.argmin(_angle_distance(theta, theta[t1] + offset)))
        best = max(second, key=lambda m: magnitudes[m][t2].max())
        out += [(f"{letter}1", first, int(t1), int(n1)),
                (f"{letter}2", best, t2, int(np.argmax(magnitudes[best][t2])))]
    return out


# --- tables -> arrays ---------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Cube:
    """Rows of a table as dense arrays: jobs x orientations x nodes.

    Attributes
    ----------
    meta : DataFrame
        One row per job (key columns, ``seed``, ``job_id`` as present), in array order.
    theta : ndarray (T,)
        Orientations (degrees); ``[nan]`` for a table without ``theta``.
    x, y : ndarray (N,)
        Node coordinates (m).
    values : dict[str, ndarray (J, T, N)]
    """

    meta: pd.DataFrame
    theta: np.ndarray
    x: np.ndarray
    y: np.ndarray
    values: dict[str, np.ndarray]


def to_cube(frame: pd.DataFrame, columns: list[str], job_col: str | None = "job_id") -> Cube:
    """Arrange a table with the same nodes (and orientations) for every job as dense arrays.

    Raises
    ------
    ValueError
        If the jobs do not share the same nodes and orientations.
    """
    n = len(frame)
    jobs = frame[job_col].to_numpy() if job_col else np.zeros(n, dtype=int)
    job_codes, job_ids = pd.factorize(jobs, sort=True)
    theta = frame["theta"].to_numpy(float) if "theta" in frame else np.zeros(n)
    x, y = frame["x"].to_numpy(float), frame["y"].to_numpy(float)
    n_j, n_t = len(job_ids), len(np.unique(theta))
    counts = np.bincount(job_codes)
    if n_j == 0 or n % (n_j * n_t) or np.any(counts != counts[0]):
        raise ValueError("every job must have the same nodes and orientations")
    shape = (n_j, n_t, n // (n_j * n_t))
    # Fast path: rows grouped by job, every job in the order of the first (as the store writes
    # them); sort the first job's rows by (theta, x, y) and apply that to all. Else sort all.
    by_job = np.argsort(job_codes, kind="stable").reshape(n_j, -1)
    first = by_job[0]
    order = by_job[:, np.lexsort((y[first], x[first], theta[first]))].ravel()
    if not _same_grid(theta, x, y, order, shape):
        order = np.lexsort((y, x, theta, job_codes))
        if not _same_grid(theta, x, y, order, shape):
            raise ValueError("every job must have the same nodes and orientations")
    grid = {k: v[order].reshape(shape) for k, v in (("t", theta), ("x", x), ("y", y))}
    if "theta" not in frame:
        grid["t"] = np.full(shape, np.nan)
    meta_cols = [c for c in (*SCENARIO_KEYS, "seed", "job_id") if c in frame.columns]
    return Cube(
        meta=frame[meta_cols].iloc[order.reshape(n_j, -1)[:, 0]].reset_index(drop=True),
        theta=grid["t"][0, :, 0],
        x=grid["x"][0, 0],
        y=grid["y"][0, 0],
        values={c: frame[c].to_numpy(float)[order].reshape(shape) for c in columns},
    )


def _same_grid(theta, x, y, order: np.ndarray, shape: tuple[int, int, int]) -> bool:
    """True when ``order`` puts every job's rows on one (theta, node) grid, nodes in (x, y) order.

    Coordinates must agree exactly (they come from one mesh).
    """
    t, xs, ys = (v[order].reshape(shape) for v in (theta, x, y))
    sorted_nodes = np.all((np.diff(xs[0, 0]) > 0) | ((np.diff(xs[0, 0]) == 0)
                                                     & (np.diff(ys[0, 0]) > 0)))
    return bool(sorted_nodes and np.all(np.diff(t[0, :, 0]) > 0) and (t == t[:1, :, :1]).all()
                and (xs == xs[:1, :1]).all() and (ys == ys[:1, :1]).all())


def split_kinds(frame: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(static rows, total rows) of a table read from the store (its ``kind`` column)."""
    kind = frame["kind"].astype(str)
    return frame[kind == "static"], frame[kind == "total"]


def _present(keys: tuple[str, ...], *frames: pd.DataFrame) -> list[str]:
    """The keys that are columns of every frame."""
    return [k for k in keys if all(k in f.columns for f in frames)]


def scenario_pairs(
    static: pd.DataFrame, total: pd.DataFrame
) -> Iterator[tuple[pd.DataFrame, pd.DataFrame]]:
    """(static rows, total rows) per scenario (``SCENARIO_KEYS``), in sorted scenario order.

    The static job of a scenario is the one with the same ``MATCH_KEYS`` (path and bridge).
    Scenarios without a static job are skipped.

    Raises
    ------
    ValueError
        If more than one static job matches a scenario.
    """
    scen, match = _present(SCENARIO_KEYS, total), _present(MATCH_KEYS, static, total)
    for key, rows in total.groupby(scen, dropna=False, sort=True, observed=True):
        sel = np.ones(len(static), dtype=bool)
        for k in match:
            sel &= static[k].to_numpy() == rows[k].iloc[0]
        base = static[sel]
        if "job_id" in base and base["job_id"].nunique() > 1:
            where = dict(zip(scen, key, strict=True))
            raise ValueError(f"several static jobs match scenario {where}")
        if not base.empty:
            yield base, rows


def _columns(kinds: dict[str, tuple[str, float]], frame: pd.DataFrame) -> list[str]:
    """The columns of the moment types ``kinds`` that hold data in ``frame``."""
    return [c for c, _ in kinds.values() if c in frame and frame[c].notna().any()]


@dataclass(frozen=True, eq=False)
class Scenario:
    """One scenario as arrays: its static job and its total jobs (planes None if absent)."""

    static_env: Cube
    total_env: Cube
    static_planes: Cube | None = None
    total_planes: Cube | None = None


def scenarios(
    static_env: pd.DataFrame, total_env: pd.DataFrame,
    static_planes: pd.DataFrame | None = None, total_planes: pd.DataFrame | None = None,
) -> Iterator[Scenario]:
    """Pair each scenario's total jobs with their static job (:func:`scenario_pairs`) as cubes."""
    env_cols = _columns(MOMENTS, static_env)
    with_planes = static_planes is not None and total_planes is not None
    pl_cols = _columns(PLANE_MOMENTS, static_planes) if with_planes else []
    for base, rows in scenario_pairs(static_env, total_env):
        sc = Scenario(to_cube(base, env_cols), to_cube(rows, env_cols))
        if pl_cols:
            s_pl = static_planes[static_planes["job_id"].isin(base["job_id"].unique())]
            t_pl = total_planes[total_planes["job_id"].isin(rows["job_id"].unique())]
            sc = replace(sc, static_planes=to_cube(s_pl, pl_cols),
                         total_planes=to_cube(t_pl, pl_cols))
        yield sc


def _magnitudes(static: Cube, total: Cube, kinds: dict) -> dict[str, tuple]:
    """Moment type -> (static (T, N), total (J, T, N)) magnitudes in its sense, and the sign."""
    return {m: (sign * static.values[c][0], sign * total.values[c], sign)
            for m, (c, sign) in kinds.items() if c in static.values}


# --- per-job factors and per-node DAF -----------------------------------------------------------


def _factor_rows(
    cube: Cube, moment: str, theta: np.ndarray, amp: Amplification, sign: float
) -> pd.DataFrame:
    """One row per job and orientation of an :class:`Amplification`."""
    n_j, n_t = amp.total_max.shape
    rows = cube.meta.loc[cube.meta.index.repeat(n_t)].reset_index(drop=True)
    d_ok = np.isfinite(amp.daf_max).ravel()
    return rows.assign(
        moment=moment,
        theta=np.tile(theta, n_j),
        static_max=np.tile(sign * amp.static_max, n_j),
        static_x=np.tile(cube.x[amp.static_arg], n_j),
        static_y=np.tile(cube.y[amp.static_arg], n_j),
        total_max=sign * amp.total_max.ravel(),
        total_x=cube.x[amp.total_arg].ravel(),
        total_y=cube.y[amp.total_arg].ravel(),
        fdaf=amp.fdaf.ravel(),
        daf_ref=amp.daf_ref.ravel(),
        daf_max=amp.daf_max.ravel(),
        daf_max_x=np.where(d_ok, cube.x[amp.daf_arg].ravel(), np.nan),
        daf_max_y=np.where(d_ok, cube.y[amp.daf_arg].ravel(), np.nan),
    )


def _point_rows(
    cube: Cube, label: str, point: tuple[int, int], static: np.ndarray, total: np.ndarray,
    sign: float, rel_tol: float,
) -> pd.DataFrame:
    """Rows of a critical point: its static value is the reference (fdaf, daf_ref at the point)."""
    ti, ni = point
    amp = amplification(static[ti : ti + 1], total[:, ti : ti + 1], rel_tol)
    ref = static[ti, ni] if static[ti, ni] > 0.0 else np.nan
    amp = replace(amp, static_max=np.array([ref]), static_arg=np.array([ni]),
                  fdaf=amp.total_max / ref, daf_ref=total[:, ti : ti + 1, ni] / ref)
    return _factor_rows(cube, label, cube.theta[ti : ti + 1], amp, sign)


def _scenario_factors(sc: Scenario, rel_tol: float) -> list[pd.DataFrame]:
    """Factor rows of one scenario: envelope types, plane types per theta and over theta, S1..T2."""
    out = []
    for m, (static, total, sign) in _magnitudes(sc.static_env, sc.total_env, MOMENTS).items():
        amp = amplification(static, total, rel_tol)
        out.append(_factor_rows(sc.total_env, m, sc.total_env.theta, amp, sign))
    if sc.static_planes is None:
        return out
    tc = sc.total_planes
    mags = _magnitudes(sc.static_planes, tc, PLANE_MOMENTS)
    for m, (static, total, sign) in mags.items():
        out.append(_factor_rows(tc, m, tc.theta, amplification(static, total, rel_tol), sign))
        amp = amplification(static.max(axis=0)[None], total.max(axis=1)[:, None], rel_tol)
        out.append(_factor_rows(tc, m, np.array([np.nan]), amp, sign))
    for label, m, ti, ni in critical_points({m: v[0] for m, v in mags.items()}, tc.theta):
        out.append(_point_rows(tc, label, (ti, ni), *mags[m], rel_tol))
    return out


def _concat(frames: list[pd.DataFrame]) -> pd.DataFrame:
    """Concatenation of frames (an empty frame for none)."""
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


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
    return _concat([f for sc in scenarios(static_env, total_env, static_planes, total_planes)
                    for f in _scenario_factors(sc, rel_tol)])


def _node_daf(static: Cube, total: Cube, rel_tol: float, over_theta: bool) -> list[pd.DataFrame]:
    """Long per-node DAF rows of one scenario."""
    kinds = MOMENTS if np.isnan(total.theta).all() else PLANE_MOMENTS
    out = []
    for m, (st, tt, sign) in _magnitudes(static, total, kinds).items():
        theta = total.theta
        if over_theta:
            st, tt, theta = st.max(axis=0)[None], tt.max(axis=1)[:, None], np.array([np.nan])
        n_j, n_t, n_n = tt.shape
        rows = total.meta.loc[total.meta.index.repeat(n_t * n_n)].reset_index(drop=True)
        out.append(rows.assign(
            moment=m, theta=np.tile(np.repeat(theta, n_n), n_j), x=np.tile(total.x, n_j * n_t),
            y=np.tile(total.y, n_j * n_t), static=np.tile(sign * st.ravel(), n_j),
            total=sign * tt.ravel(), daf=amplification(st, tt, rel_tol).daf.ravel(),
        ))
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
    cols = _columns(kinds, static)
    return _concat([f for base, rows in scenario_pairs(static, total)
                    for f in _node_daf(to_cube(base, cols), to_cube(rows, cols), rel_tol,
                                       over_theta)])


def _critical_rows(mags: dict[str, np.ndarray], cube: Cube, keys: dict) -> list[dict]:
    """Rows of the critical orientations of one analysis (magnitudes (T, N) per plane type)."""
    return [{**keys, "label": label, "moment": m, "theta": cube.theta[ti], "x": cube.x[ni],
             "y": cube.y[ni], "value": PLANE_MOMENTS[m][1] * mags[m][ti, ni]}
            for label, m, ti, ni in critical_points(mags, cube.theta)]


def critical_orientations(planes: pd.DataFrame, by: list[str] | None = None) -> pd.DataFrame:
    """The critical orientations S1, S2 (sagging m_n), H1, H2 (hogging m_n), T1, T2 (m_nt).

    Parameters
    ----------
    planes : DataFrame
        Plane rows of one or more static jobs, or design planes (:func:`design_planes`).
    by : list of str, optional
        Columns identifying one analysis (default: the match keys and ``job_id`` present).

    Returns
    -------
    DataFrame
        ``by`` columns, ``label``, ``moment``, ``theta`` (deg), ``x``, ``y`` (m), ``value``
        (signed kN m/m).
    """
    by = by if by is not None else _present((*MATCH_KEYS, "job_id"), planes)
    rows = []
    for key, group in planes.groupby(by, dropna=False, sort=True, observed=True):
        cube = to_cube(group, [c for c, _ in PLANE_MOMENTS.values()], job_col=None)
        mags = {m: sign * cube.values[c][0] for m, (c, sign) in PLANE_MOMENTS.items()}
        rows += _critical_rows(mags, cube, dict(zip(by, key, strict=True)))
    return pd.DataFrame(rows)


# --- design moments ---------------------------------------------------------------------------


def _wa_bound(v: dict[str, Any]) -> dict[str, Any]:
    """Wood-Armer bound (see :func:`wood_armer_bound`) from envelope arrays or columns."""
    a = np.maximum(v["mxy_max"], -v["mxy_min"])
    return {"wa_mx_bottom": np.maximum(0.0, v["mx_max"] + a),
            "wa_my_bottom": np.maximum(0.0, v["my_max"] + a),
            "wa_mx_top": np.minimum(0.0, v["mx_min"] - a),
            "wa_my_top": np.minimum(0.0, v["my_min"] - a)}


def wood_armer_bound(env: pd.DataFrame) -> pd.DataFrame:
    """Conservative Wood-Armer design moments from per-node envelopes (kN m/m).

    The stored envelopes are not simultaneous, so Wood-Armer cannot be applied exactly. In every
    branch of Wood-Armer, bottom m_x* <= max(m_x + |m_xy|, 0) at each instant (the corrected
    branch adds |m_xy^2 / m_y| < |m_xy|), hence ``wa_mx_bottom = max(0, mx_max + max|m_xy|)`` and
    ``wa_mx_top = min(0, mx_min - max|m_xy|)``, likewise for y, bound the exact envelopes of
    :func:`campaign.physics.planes.wood_armer_envelopes`; they equal them for proportional
    loading without a branch change.
    """
    return pd.DataFrame(_wa_bound(env), index=env.index)


def _over_seeds(v: np.ndarray, upper: bool, quantile: float | None) -> np.ndarray:
    """Max (min) over the job axis, or the quantile q (1 - q) over it."""
    if quantile is None:
        return v.max(axis=0) if upper else v.min(axis=0)
    return np.quantile(v, quantile if upper else 1.0 - quantile, axis=0)


def _keys_of(cube: Cube) -> dict[str, Any]:
    """Scenario key values of a cube (from its first job)."""
    return {k: cube.meta[k].iloc[0] for k in SCENARIO_KEYS if k in cube.meta}


def _design_planes(pl: Cube, quantile: float | None) -> pd.DataFrame:
    """Design planes of one scenario: one row per (theta, node)."""
    n_t, n_n = pl.theta.size, pl.x.size
    vals = {c: _over_seeds(pl.values[c], c.endswith("max"), quantile).ravel()
            for c, _ in PLANE_MOMENTS.values()}
    return pd.DataFrame({**_keys_of(pl), "x": np.tile(pl.x, n_t), "y": np.tile(pl.y, n_t),
                         "theta": np.repeat(pl.theta, n_n), **vals})


def _design_nodes(env: Cube, pl: Cube | None, quantile: float | None) -> pd.DataFrame:
    """Design moments of one scenario: one row per node (see :func:`design_moments`)."""
    v = {c: env.values[c][:, 0] for c, _ in MOMENTS.values() if c in env.values}
    if all(c in env.values for c in WOOD_ARMER):
        v.update({c: env.values[c][:, 0] for c in WOOD_ARMER})  # exact, from the crossings
    elif len(v) == len(MOMENTS):
        v.update(_wa_bound(v))
    cols = {c: _over_seeds(a, c.endswith(("max", "bottom")), quantile) for c, a in v.items()}
    if pl is not None:
        hi = _over_seeds(pl.values["mn_max"], True, quantile)
        lo = _over_seeds(pl.values["mn_min"], False, quantile)
        tw = np.maximum(_over_seeds(pl.values["mnt_max"], True, quantile),
                        -_over_seeds(pl.values["mnt_min"], False, quantile))
        n = np.arange(env.x.size)
        for name, arr, at in (("mn_max", hi, hi.argmax(0)), ("mn_min", lo, lo.argmin(0)),
                              ("mnt_abs", tw, tw.argmax(0))):
            cols[name], cols[f"{name}_theta"] = arr[at, n], pl.theta[at]
    return pd.DataFrame({**_keys_of(env), "x": env.x, "y": env.y, **cols})


def _by_scenario(frame: pd.DataFrame, cols: list[str]) -> Iterator[Cube]:
    """Cubes of the total rows of each scenario."""
    for _, rows in frame.groupby(_present(SCENARIO_KEYS, frame), dropna=False, sort=True,
                                 observed=True):
        yield to_cube(rows, cols)


def design_planes(total_planes: pd.DataFrame, quantile: float | None = None) -> pd.DataFrame:
    """Per scenario, node and theta: total m_n, m_nt envelopes over seeds (kN m/m).

    ``quantile`` q: the q-quantile over seeds of the maxima and the (1 - q)-quantile of the
    minima instead of the envelope.
    """
    cols = [c for c, _ in PLANE_MOMENTS.values()]
    return _concat([_design_planes(c, quantile) for c in _by_scenario(total_planes, cols)])


def design_moments(
    total_env: pd.DataFrame, total_planes: pd.DataFrame | None = None,
    quantile: float | None = None,
) -> pd.DataFrame:
    """Per scenario and node: design envelopes of the total moments over seeds (kN m/m).

    Columns ``mx_max`` ... ``mxy_min`` (envelope over seeds, or the ``quantile`` as in
    :func:`design_planes`), ``wa_mx_bottom``, ``wa_my_bottom`` (>= 0), ``wa_mx_top``,
    ``wa_my_top`` (<= 0): the exact Wood-Armer envelopes of each crossing when the table has
    them (the engine computes them from the simultaneous moments of every instant), else
    :func:`wood_armer_bound` per seed; then over seeds. With planes also
    ``mn_max``, ``mn_min``, ``mnt_abs`` (largest |m_nt|) over theta and the ``*_theta`` (deg)
    where they occur.
    """
    cols = _columns(MOMENTS, total_env) + [c for c in WOOD_ARMER if c in total_env.columns]
    envs = list(_by_scenario(total_env, cols))
    pls = [None] * len(envs)
    if total_planes is not None and not total_planes.empty:
        pls = list(_by_scenario(total_planes, [c for c, _ in PLANE_MOMENTS.values()]))
    return _concat([_design_nodes(e, p, quantile) for e, p in zip(envs, pls, strict=True)])


# --- statistics over seeds ---------------------------------------------------------------------


def _boot_counts(n: int, n_boot: int, seed: int) -> np.ndarray:
    """(n_boot, n) resampling counts, one bootstrap sample of size n a row; seeded by (seed, n)."""
    rng = np.random.default_rng([seed, n])
    return rng.multinomial(n, np.full(n, 1.0 / n), size=n_boot)


def _block_stats(
    v: np.ndarray, n_boot: int, seed: int, level: float, chunk: int = 2048
) -> dict[str, np.ndarray]:
    """Statistics of each row of ``v`` (G, n): all groups of one sample size, vectorised."""
    g, n = v.shape
    q = np.percentile(v, [5.0, 50.0, 95.0], axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        std = v.std(axis=1, ddof=1) if n > 1 else np.full(g, np.nan)
    ci = np.full((2, g), np.nan)
    if n > 1:
        counts = _boot_counts(n, n_boot, seed).T / n
        tails = [(1.0 - level) / 2.0, (1.0 + level) / 2.0]
        for start in range(0, g, chunk):
            means = v[start : start + chunk] @ counts
            ci[:, start : start + chunk] = np.quantile(means, tails, axis=1)
    return {"n": np.full(g, n), "mean": v.mean(axis=1), "std": std, "p5": q[0], "p50": q[1],
            "p95": q[2], "ci_low": ci[0], "ci_high": ci[1]}


def grouped_statistics(
    values: np.ndarray, codes: np.ndarray, n_groups: int, n_boot: int = N_BOOT,
    seed: int = BOOT_SEED, level: float = LEVEL,
) -> dict[str, np.ndarray]:
    """Statistics of ``values`` per group code (0..n_groups-1); non-finite values are dropped.

    Returns
    -------
    dict of ndarray (n_groups,)
        ``n``, ``mean``, ``std`` (ddof=1), ``p5``, ``p50``, ``p95``, ``ci_low``, ``ci_high``
        (bootstrap percentile CI of the mean), ``char_normal`` (mean + 1.645 std).
    """
    keep = np.isfinite(values)
    values, codes = np.asarray(values, float)[keep], np.asarray(codes)[keep]
    order = np.argsort(codes, kind="stable")
    values, codes = values[order], codes[order]
    sizes = np.bincount(codes, minlength=n_groups)
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    out = {k: np.full(n_groups, np.nan) for k in
           ("mean", "std", "p5", "p50", "p95", "ci_low", "ci_high")}
    out["n"] = np.zeros(n_groups, dtype=int)
    for n in np.unique(sizes[sizes > 0]):
        groups = np.flatnonzero(sizes == n)
        block = _block_stats(values[starts[groups, None] + np.arange(n)], n_boot, seed, level)
        for k, v in block.items():
            out[k][groups] = v
    out["char_normal"] = out["mean"] + NORMAL_95 * out["std"]
    return out


def bootstrap_mean_ci(
    sample: np.ndarray, n_boot: int = N_BOOT, seed: int = BOOT_SEED, level: float = LEVEL
) -> tuple[float, float]:
    """Bootstrap percentile confidence interval of the mean of a 1-D sample (NaN if n < 2)."""
    stats = grouped_statistics(np.asarray(sample, float), np.zeros(len(sample), int), 1,
                               n_boot, seed, level)
    return float(stats["ci_low"][0]), float(stats["ci_high"][0])


def seed_statistics(
    frame: pd.DataFrame, values: list[str], by: list[str], n_boot: int = N_BOOT,
    seed: int = BOOT_SEED, level: float = LEVEL,
) -> pd.DataFrame:
    """Statistics over the rows of each group (the seeds of a scenario), one row per quantity.

    Parameters
    ----------
    frame : DataFrame
    values : list of str
        Columns to summarise (NaN values are left out of their group's sample).
    by : list of str
        Grouping columns (NaN is a group of its own).

    Returns
    -------
    DataFrame
        ``by`` columns, ``quantity`` and the columns of :func:`grouped_statistics`.
    """
    codes = frame.groupby(by, dropna=False, sort=True, observed=True).ngroup().to_numpy()
    groups, first = np.unique(codes, return_index=True)
    keys = frame[by].iloc[first].reset_index(drop=True)
    out = []
    for col in values:
        st = grouped_statistics(frame[col].to_numpy(float), codes, len(groups), n_boot, seed,
                                level)
        out.append(keys.assign(quantity=col, **st))
    return pd.concat(out, ignore_index=True)


# --- the stats/ tables of a store -------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class StatsTables:
    """The ``stats/`` tables of a store.

    Attributes
    ----------
    factors : per total job, :func:`job_factors`.
    summary : :func:`seed_statistics` of ``FACTOR_VALUES`` per scenario, moment and theta.
    node_summary : statistics of the DAF at every node per scenario and moment type (envelope
        types, and plane types over theta).
    critical : :func:`critical_orientations` of each static job.
    design : :func:`design_moments` per scenario (``design_quantile`` None: the envelope).
    design_critical : :func:`critical_orientations` of the design planes of each scenario.
    key : str
        Hash of the finished job ids and the parameters the tables were computed from.
    """

    factors: pd.DataFrame
    summary: pd.DataFrame
    node_summary: pd.DataFrame
    critical: pd.DataFrame
    design: pd.DataFrame
    design_critical: pd.DataFrame
    key: str


def _table_names() -> list[str]:
    """Names of the DataFrame fields of :class:`StatsTables`."""
    return [f.name for f in fields(StatsTables) if f.name != "key"]


def _as_store(store: Store | str | os.PathLike[str]) -> Store:
    """An opened store."""
    return store if isinstance(store, Store) else open_store(store)


def stats_key(store: Store, **params: Any) -> str:
    """Hash of the store's finished job ids, the statistics parameters and ``STATS_FORMAT``."""
    text = json.dumps({"format": STATS_FORMAT, "done": sorted(store.done_ids()), **params},
                      sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _read_cube(store: Store, table: str, jobs: pd.DataFrame, kinds: dict) -> Cube | None:
    """Cube of some jobs' rows of a table; keys from the job table (read only value columns).

    Reads each job's file directly (no dataset scan, no per-row text columns): every file of
    a table holds the same grid in the same row order, which is checked; a store whose files
    differ falls back to the general :func:`to_cube`.
    """
    ids = sorted(jobs["job_id"])
    if not ids:
        return None
    kind_of = dict(zip(jobs["job_id"], jobs["kind"].astype(str), strict=True))
    grid_cols = ["x", "y", *(["theta"] if table == "planes" else [])]
    files = [store.data_path(table, kind_of[j], j) for j in ids]
    if not all(f.exists() for f in files):
        return None
    present = set(pq.read_schema(files[0]).names)
    value_cols = [c for c, _ in kinds.values()] + [c for c in WOOD_ARMER if c in present]
    tables = [pq.read_table(f, columns=grid_cols + value_cols) for f in files]
    grid = {c: tables[0].column(c).to_numpy() for c in grid_cols}
    if any(not np.array_equal(t.column(c).to_numpy(), grid[c]) for t in tables[1:]
           for c in grid_cols):
        frame = pd.concat([t.to_pandas().assign(job_id=j) for t, j in zip(tables, ids,
                                                                           strict=True)])
        cube = to_cube(frame, value_cols)
    else:
        theta = grid.get("theta", np.zeros(len(grid["x"])))
        order = np.lexsort((grid["y"], grid["x"], theta))
        n_t = len(np.unique(theta))
        shape = (n_t, len(order) // n_t)
        x, y, t = (v[order].reshape(shape) for v in (grid["x"], grid["y"], theta))
        values = {c: np.stack([tb.column(c).to_numpy().astype(float)[order].reshape(shape)
                               for tb in tables]) for c in value_cols}
        cube = Cube(meta=pd.DataFrame({"job_id": ids}),
                    theta=t[:, 0] if "theta" in grid else np.array([np.nan]),
                    x=x[0], y=y[0], values=values)
    meta_cols = [c for c in (*SCENARIO_KEYS, "seed", "job_id") if c in jobs]
    meta = cube.meta[["job_id"]].merge(jobs[meta_cols], on="job_id", how="left")
    return replace(cube, meta=meta)


def _scenario_tables(st: Store, base: pd.DataFrame, rows: pd.DataFrame, p: dict) -> dict:
    """Factors, node DAF, design rows and design critical points of one scenario."""
    sc = Scenario(_read_cube(st, "envelopes", base, MOMENTS),
                  _read_cube(st, "envelopes", rows, MOMENTS),
                  _read_cube(st, "planes", base, PLANE_MOMENTS),
                  _read_cube(st, "planes", rows, PLANE_MOMENTS))
    if sc.static_planes is None or sc.total_planes is None:
        sc = replace(sc, static_planes=None, total_planes=None)
    tol, q = p["rel_tol"], p["design_quantile"]
    nodes = _node_daf(sc.static_env, sc.total_env, tol, False)
    tables = {"factors": _scenario_factors(sc, tol),
              "design": [_design_nodes(sc.total_env, sc.total_planes, q)]}
    if sc.total_planes is not None:
        nodes += _node_daf(sc.static_planes, sc.total_planes, tol, True)
        dp = sc.total_planes
        mags = {m: sign * _over_seeds(dp.values[c], sign > 0, q)
                for m, (c, sign) in PLANE_MOMENTS.items()}
        tables["design_critical"] = [pd.DataFrame(_critical_rows(mags, dp, _keys_of(dp)))]
    tables["nodes"] = nodes
    return tables


def _static_critical(st: Store, static: pd.DataFrame) -> pd.DataFrame:
    """Critical orientations of every static job."""
    out = []
    for _, job in static.iterrows():
        cube = _read_cube(st, "planes", job.to_frame().T, PLANE_MOMENTS)
        if cube is not None:
            mags = {m: sign * cube.values[c][0] for m, (c, sign) in PLANE_MOMENTS.items()}
            keys = {k: job[k] for k in (*MATCH_KEYS, "job_id") if k in job}
            out.append(pd.DataFrame(_critical_rows(mags, cube, keys)))
    return _concat(out)


def compute_stats(
    store: Store | str | os.PathLike[str], rel_tol: float = DAF_REL_TOL, n_boot: int = N_BOOT,
    seed: int = BOOT_SEED, design_quantile: float | None = None, write: bool = True,
) -> StatsTables:
    """Compute the statistics of a store's finished jobs, one scenario at a time.

    Parameters
    ----------
    store : Store or path
    rel_tol : float
        DAF guard (see module docstring).
    n_boot, seed : int
        Bootstrap resamples and seed.
    design_quantile : float, optional
        Design moments as this quantile over seeds instead of the envelope over seeds.
    write : bool
        Write the tables to ``<store>/stats/`` (atomically, the manifest last).
    """
    st = _as_store(store)
    params = {"rel_tol": rel_tol, "n_boot": n_boot, "seed": seed,
              "design_quantile": design_quantile}
    key = stats_key(st, **params)
    jobs = st.jobs()
    parts: dict[str, list[pd.DataFrame]] = {}
    if not jobs.empty:
        static, total = split_kinds(jobs[jobs["job_id"].isin(st.done_ids())])
        for base, rows in scenario_pairs(static, total):
            for name, frames in _scenario_tables(st, base, rows, params).items():
                parts.setdefault(name, []).extend(frames)
        parts["critical"] = [_static_critical(st, static)]
    cat = {k: _concat(v) for k, v in parts.items()}
    factors, nodes, empty = cat.get("factors", pd.DataFrame()), cat.get("nodes"), pd.DataFrame()
    scen = _present(SCENARIO_KEYS, factors)
    tables = StatsTables(
        factors=factors,
        summary=seed_statistics(factors, list(FACTOR_VALUES), [*scen, "moment", "theta"],
                                n_boot, seed) if not factors.empty else empty,
        node_summary=seed_statistics(nodes, ["daf"], [*scen, "moment", "x", "y"], n_boot, seed)
        if nodes is not None and not nodes.empty else empty,
        critical=cat.get("critical", empty),
        design=cat.get("design", empty),
        design_critical=cat.get("design_critical", empty),
        key=key,
    )
    if write:
        save_stats(st, tables, params)
    return tables


def _atomic_write(dest: Path, data: bytes | pd.DataFrame) -> None:
    """Write ``dest`` through a temporary file in its directory and ``os.replace``."""
    tmp = dest.with_name(f".{dest.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp")
    try:
        if isinstance(data, pd.DataFrame):
            data.to_parquet(tmp, index=False)
        else:
            tmp.write_bytes(data)
        os.replace(tmp, dest)
    finally:
        tmp.unlink(missing_ok=True)


def save_stats(store: Store, tables: StatsTables, params: dict[str, Any]) -> Path:
    """Write ``<store>/stats/<table>.parquet`` and, last, ``manifest.json``."""
    directory = store.root / STATS_DIR
    directory.mkdir(parents=True, exist_ok=True)
    (directory / "manifest.json").unlink(missing_ok=True)
    for name in _table_names():
        _atomic_write(directory / f"{name}.parquet", getattr(tables, name))
    manifest = {"format": STATS_FORMAT, "key": tables.key, "params": params}
    _atomic_write(directory / "manifest.json", json.dumps(manifest, indent=1).encode())
    return directory


def _manifest(store: Store) -> dict[str, Any] | None:
    """The stats manifest, or None."""
    path = store.root / STATS_DIR / "manifest.json"
    return json.loads(path.read_text(encoding="utf-8")) if path.is_file() else None


def _defaults() -> dict[str, Any]:
    """Default parameters of :func:`compute_stats`."""
    return {"rel_tol": DAF_REL_TOL, "n_boot": N_BOOT, "seed": BOOT_SEED, "design_quantile": None}


def stats_current(store: Store | str | os.PathLike[str]) -> bool:
    """True when ``stats/`` holds the statistics of the store's present finished jobs."""
    st = _as_store(store)
    man = _manifest(st)
    return man is not None and man.get("key") == stats_key(st, **man.get("params", {}))


def load_stats(store: Store | str | os.PathLike[str], **params: Any) -> StatsTables:
    """The store's statistics: read from ``stats/`` if current, else recomputed and written.

    Parameters
    ----------
    store : Store or path
    **params
        Parameters of :func:`compute_stats` (default: those of the stored tables, else the
        defaults); stored tables of other parameters or other finished jobs are recomputed.
    """
    st = _as_store(store)
    man = _manifest(st)
    chosen = {**_defaults(), **(man.get("params", {}) if man and not params else {}), **params}
    if man is not None and man.get("key") == stats_key(st, **chosen):
        directory = st.root / STATS_DIR
        frames = {n: pd.read_parquet(directory / f"{n}.parquet") for n in _table_names()}
        return StatsTables(**frames, key=man["key"])
    return compute_stats(st, **chosen)
