"""The planes rows a lean store keeps of a crossing (:mod:`campaign.store.lean` says which).

The reference nodes come from the crossing's static envelopes: its own (a random bridge or
vehicle), or those of its path's static job, computed once per process by the same engine
call on the same model as the static job itself (so the same values, bit for bit).
"""

from __future__ import annotations

import dataclasses
from collections import OrderedDict
from typing import NamedTuple

import numpy as np

from campaign.columns import TOTAL
from campaign.engine import Envelopes
from campaign.run.execute import JobResult, _run_job, current_engine
from campaign.run.record import static_id

MAX_STATICS = 16
"""Static references a process keeps for the lean selection (least recently used dropped)."""

_PLANES = ("mn_max", "mn_min", "mnt_max", "mnt_min")
_SENSE = {"mn_max": 1.0, "mn_min": -1.0, "mnt_max": 1.0, "mnt_min": -1.0}
"""Each plane column's sense: its magnitudes are ``sense * value`` (as in
:data:`campaign.columns.PLANE_MOMENTS`)."""


class StaticPicks(NamedTuple):
    """What the lean selection takes of a crossing's static envelopes, per plane column.

    Attributes
    ----------
    nodes : dict[str, ndarray]
        Column -> (T,) int: on each orientation, the position (in (x, y) node order) of the
        first node of the largest static magnitude.
    ref : dict[str, int]
        Column -> the position of the reference node over theta (the first node of the largest
        static envelope over all orientations).
    """

    nodes: dict[str, np.ndarray]
    ref: dict[str, int]


def static_picks(static: Envelopes, order: np.ndarray) -> StaticPicks:
    """The static reference positions of :func:`lean_masks` (nodes in the order ``order``)."""
    nodes, ref = {}, {}
    for col in _PLANES:
        sta = _SENSE[col] * getattr(static, col)[:, order].astype(np.float32)
        nodes[col] = sta.argmax(axis=1)
        ref[col] = int(sta.max(axis=0).argmax())
    return StaticPicks(nodes, ref)


def node_order(envelopes: Envelopes) -> np.ndarray:
    """The nodes in (x, y) order, as the analysis orders them (indices)."""
    return np.lexsort((envelopes.node_y, envelopes.node_x))


def lean_masks(total: Envelopes, static: Envelopes,
               picks: StaticPicks | None = None) -> dict[str, np.ndarray]:
    """Plane column -> (T, N) bool: the (orientation, node) values a lean store keeps of it.

    Of each column, on every orientation: the first node of the crossing's extreme and the
    first node of the largest static magnitude (the reference node); and at the first node of
    the largest static envelope over all orientations (the reference node over theta), the
    orientation of the crossing's extreme there. Computed on float32 values, as stored, with
    the nodes in (x, y) order, as the analysis orders them, so that ties fall as in the
    analysis of the stored rows. ``picks``: :func:`static_picks` of ``static`` (computed here
    when not given).
    """
    n_t, n_n = total.mn_max.shape
    if n_t == 0 or n_n == 0:  # a beam: no planes
        return {c: np.zeros((n_t, n_n), dtype=bool) for c in _PLANES}
    order = node_order(total)
    picks = static_picks(static, order) if picks is None else picks
    rows = np.arange(n_t)
    out = {}
    for col in _PLANES:
        # the first largest magnitude: the first max of a *_max column, the first min of a
        # *_min one (the magnitude is its negation, an exact operation)
        first = np.argmax if _SENSE[col] > 0 else np.argmin
        tot = getattr(total, col)[:, order].astype(np.float32)
        keep = out[col] = np.zeros((n_t, n_n), dtype=bool)
        keep[rows, order[first(tot, axis=1)]] = True
        keep[rows, order[picks.nodes[col]]] = True
        ref = picks.ref[col]
        keep[first(tot[:, ref]), order[ref]] = True
    return out


def lean_planes_columns(total: Envelopes, static: Envelopes,
                        picks: StaticPicks | None = None) -> dict[str, np.ndarray]:
    """The rows of ``total.planes_columns()`` where a lean store keeps a value of some column
    (same columns and row order), each column NaN where it keeps none (``picks`` as for
    :func:`lean_masks`)."""
    masks = lean_masks(total, static, picks)
    ti, ni = np.nonzero(np.logical_or.reduce(list(masks.values())))  # theta-major, as stored
    cols = {"x": total.node_x[ni], "y": total.node_y[ni],
            "theta": total.theta_deg.astype(np.int16)[ti]}
    for col, keep in masks.items():
        cols[col] = np.where(keep[ti, ni], getattr(total, col)[ti, ni], np.nan)
    return cols


class Reference(NamedTuple):
    """The static envelopes a crossing is compared with, and their :class:`StaticPicks`."""

    static: Envelopes
    picks: StaticPicks


def reference_of(static: Envelopes) -> Reference:
    """The reference of static envelopes ``static``."""
    return Reference(static, static_picks(static, node_order(static)))


_STATICS: OrderedDict[str, Reference] = OrderedDict()
"""Static job id -> its reference, of the statics this process computed (at most
``MAX_STATICS``)."""


def reference_static(result: JobResult) -> Reference:
    """The reference of a done crossing (see the module docstring): the one it carries
    (``JobResult.lean_reference``), of its own static, or of its path's static job.

    Raises
    ------
    RuntimeError
        The static analysis fails (the crossing's static job would fail alike).
    """
    if result.lean_reference is not None:
        return result.lean_reference
    if result.static_envelopes is not None:
        return reference_of(result.static_envelopes)
    job_id = static_id(result.job)
    if job_id in _STATICS:
        _STATICS.move_to_end(job_id)
        return _STATICS[job_id]
    static = _run_job(result.job.static_job(), current_engine())
    if static.status != "done":
        raise RuntimeError(f"static job {job_id} of the lean selection failed: "
                           f"{static.reason}")
    found = _STATICS[job_id] = reference_of(static.envelopes)
    while len(_STATICS) > MAX_STATICS:
        _STATICS.popitem(last=False)
    return found


def with_reference(result: JobResult) -> JobResult:
    """A done crossing with its reference (``JobResult.lean_reference``), found in this
    thread, so that another thread encodes its lean files without an analysis of its own."""
    if result.job.kind != TOTAL:
        return result
    return dataclasses.replace(result, lean_reference=reference_static(result))
