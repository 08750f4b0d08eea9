"""The lean store mode (``storage: {planes: lean}``): what a lean crossing keeps of its planes.

A full store keeps every crossing's m_n, m_nt envelopes on every node and plane orientation
(``T x N`` rows: 180 x 361 = 64,980 on the study's mesh). A lean store keeps the same per-node
envelope table (m_x, m_y, m_xy, Wood-Armer) and, of the planes table, only the rows (same
columns, same values) at these (orientation, node) pairs of each crossing:

* on every orientation, the node of the deck's largest value of each plane column (``mn_max``,
  ``mnt_max``) and of its smallest (``mn_min``, ``mnt_min``): the crossing's maxima and their
  nodes;
* on every orientation, the reference node of each plane moment type: the node of the largest
  static magnitude on that orientation (the critical orientations S1..T2 are among them);
* on every orientation, the reference node of each plane moment type over all orientations
  (the node of the largest static envelope over theta).

Static jobs, and the own static rows of a crossing with a random bridge or vehicle, are kept
whole. The selection is made on the stored (float32) values, so ties resolve as the analysis
of a full store resolves them, and every table both modes can compute is the same, exactly.

What a lean store cannot give (the report says so where it would show them):

* the largest DAF over the deck (``daf_max`` and its node) of the plane moment types, per
  orientation, over theta and at S1..T2: it needs the DAF at every node (NaN in a lean store);
* the statistics of the DAF at every node of the plane moment types (``node_summary`` rows of
  ``mn_*``, ``mnt_*``);
* the design moments on every plane at every node (the envelope or a quantile over seeds of
  m_n and m_nt: the ``mn_max`` ... ``mnt_abs_theta`` columns of ``design``) and their critical
  locations (``design_critical``);
* queries of ``Store.planes()`` at nodes and orientations other than those kept.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa

FULL, LEAN = "full", "lean"
PLANE_MODES = (FULL, LEAN)
"""Values of ``storage.planes``."""
NOT_IN_LEAN = (
    "the largest DAF over the deck of m_n and m_nt",
    "the DAF of m_n and m_nt at every node",
    "the design moments on every plane at every node, and their critical locations",
    "the characteristic total moment and its rating factor on a plane at a node where some "
    "crossing's largest moment on that plane is elsewhere on the deck",
)
"""What a lean store cannot give, as the report words it."""


def planes_mode(meta: dict[str, Any]) -> str:
    """'full' or 'lean': the plane storage of the store described by ``meta``
    (``campaign.json``; 'full' for a store without a ``storage`` block)."""
    storage = (meta.get("config") or {}).get("storage") or {}
    return str(storage.get("planes", FULL))


def lean_grid(envelopes: pa.Table, planes: pa.Table) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(theta (deg), x, y (m)) of a lean crossing's full grid: the orientations of its planes
    file (every one is kept at some node) and the nodes of its envelope file in (x, y) order."""
    x, y = envelopes.column("x").to_numpy(), envelopes.column("y").to_numpy()
    order = np.lexsort((y, x))
    theta = np.unique(planes.column("theta").to_numpy()).astype(float)
    return theta, x[order], y[order]


def scatter_lean(tables: list[pa.Table], grid: tuple[np.ndarray, np.ndarray, np.ndarray],
                 columns: list[str], fill: Callable[[str], float]) -> dict[str, np.ndarray]:
    """Column -> (J, T, N) float64: the lean planes ``tables`` on the full ``grid``
    (:func:`lean_grid`), ``fill(column)`` where a crossing keeps no value.

    Raises
    ------
    ValueError
        A row off the grid (the files are not of one mesh).
    """
    theta, x, y = grid
    index = pd.MultiIndex.from_arrays([x, y])
    out = {c: np.full((len(tables), theta.size, x.size), fill(c)) for c in columns}
    for i, tb in enumerate(tables):
        t = tb.column("theta").to_numpy()
        ni = index.get_indexer(pd.MultiIndex.from_arrays([tb.column("x").to_numpy(),
                                                          tb.column("y").to_numpy()]))
        ti = np.minimum(np.searchsorted(theta, t), theta.size - 1)
        if (ni < 0).any() or (theta[ti] != t).any():
            raise ValueError("lean plane rows off the crossing's grid (another mesh)")
        for c in columns:
            v = tb.column(c).to_numpy(zero_copy_only=False).astype(float)
            ok = ~np.isnan(v)
            out[c][i, ti[ok], ni[ok]] = v[ok]
    return out
