"""The small assessment tables of a scenario, from its node rows and crossings' margins:
``assessment_governing`` (the governing rating factor of each traffic action),
``assessment_exceedance`` (the fitted probability that a crossing exceeds the capacity) and
``assessment_figures`` (what the report's two assessment figures draw), so that the report reads
these and never the row per node, plane and face.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from campaign.analysis.rating import RF_ACTIONS, exceedance

AXES = (0.0, 90.0)
"""The planes of a longitudinal/transverse-only check (degrees)."""


def exceedance_rows(keys: dict[str, Any], margins: np.ndarray, crossings: float
                    ) -> pd.DataFrame:
    """The ``assessment_exceedance`` rows of a scenario: per fit (``method`` 'gev', 'gumbel')
    the probability that a crossing's margin is below 1 (:func:`~campaign.analysis.rating.
    exceedance`: ``p`` with its interval, over ``crossings`` crossings, the reliability
    indices), with ``n_crossings`` and ``margin_min``, the crossings' count and smallest
    margin."""
    low = float(np.nanmin(margins)) if (~np.isnan(margins)).any() else np.nan
    return pd.DataFrame([{**keys, **exceedance(margins, crossings, method=m),
                          "n_crossings": margins.size, "margin_min": low}
                         for m in ("gev", "gumbel")])


def figure_rows(keys: dict[str, Any], rows: dict[str, Any], governing: pd.DataFrame,
                n_nodes: int) -> pd.DataFrame | None:
    """The ``assessment_figures`` rows of a scenario: ``kind`` 'map', per node the smallest
    ``rf_campaign`` over every plane and both faces (NaN where no plane is loaded); ``kind``
    'theta', per plane the three rating factors at the node and face where ``rf_campaign``
    governs (None without a governing ``rf_campaign``).

    Parameters
    ----------
    keys, rows : dict
        As for :func:`governing_rows` (``rows`` in the table's order: per face, theta-major
        over the nodes).
    governing : DataFrame
        :func:`governing_rows` of the same rows.
    n_nodes : int
    """
    best = governing[governing["action"] == "rf_campaign"]
    if best.empty:
        return None
    where = best.iloc[0]
    camp = np.asarray(rows["rf_campaign"], float).reshape(-1, n_nodes)  # (faces x T, N)
    low = np.fmin.reduce(camp, axis=0)  # NaN only where every plane and face is NaN
    x, y = (np.asarray(rows[k][:n_nodes], float) for k in ("x", "y"))
    at = np.flatnonzero((np.asarray(rows["x"]) == where["x"]) & (np.asarray(rows["y"]) ==
                        where["y"]) & (np.asarray(rows["face"]) == where["face"]))
    theta = np.asarray(rows["theta"], float)[at]
    at = at[np.argsort(theta, kind="stable")]
    cols = {**{k: [v] * (n_nodes + at.size) for k, v in keys.items()},
            "kind": ["map"] * n_nodes + ["theta"] * at.size,
            "x": np.r_[x, np.full(at.size, where["x"])],
            "y": np.r_[y, np.full(at.size, where["y"])],
            "theta": np.r_[np.full(n_nodes, np.nan), np.sort(theta)],
            "face": [None] * n_nodes + [where["face"]] * at.size}
    for action in RF_ACTIONS:
        v = np.asarray(rows[action], float)[at]
        cols[action] = np.r_[low if action == "rf_campaign" else np.full(n_nodes, np.nan), v]
    return pd.DataFrame(cols)


def governing_rows(keys: dict[str, Any], rows: dict[str, Any]) -> pd.DataFrame:
    """The ``assessment_governing`` rows of a scenario: per traffic action its smallest
    finite rating factor over every node, plane and face (the first such row of ``rows``),
    where it is, and the smallest over the planes of :data:`AXES`.

    Parameters
    ----------
    keys : dict
        The scenario's key values.
    rows : dict of array-likes
        The scenario's ``assessment`` columns, in the table's row order.

    Returns
    -------
    DataFrame
        The scenario keys, ``action``, ``rf``, ``x``, ``y``, ``theta``, ``face``, ``rf_axes``,
        ``theta_axes``, ``allowance_campaign``, ``rf_campaign_low``; an action without a
        finite rating factor has no row.
    """
    theta = np.asarray(rows["theta"], float)
    on_axes = np.isin(theta, AXES)
    out = []
    for action in RF_ACTIONS:
        v = np.asarray(rows[action], float)
        finite = np.isfinite(v)
        if not finite.any():
            continue
        best = int(np.argmin(np.where(finite, v, np.inf)))
        axes = np.flatnonzero(on_axes & finite)
        ax = axes[np.argmin(v[axes])] if axes.size else None
        out.append({**keys, "action": action, "rf": v[best],
                    "x": float(rows["x"][best]), "y": float(rows["y"][best]),
                    "theta": float(theta[best]), "face": str(rows["face"][best]),
                    "rf_axes": np.nan if ax is None else v[ax],
                    "theta_axes": np.nan if ax is None else theta[ax],
                    "allowance_campaign": float(rows["allowance_campaign"][best]),
                    "rf_campaign_low": float(rows["rf_campaign_low"][best])})
    return pd.DataFrame(out)
