"""The small-number rule: moments too small against their family's governing moment for a ratio.

A moment type's *family* is its component: m_x, m_y, m_xy, m_n or m_nt. The family's *governing
moment* is its largest static magnitude over both senses, over the deck and (m_n, m_nt) over all
plane orientations, for one static case (path and bridge). A moment type (or one orientation of
a plane type) whose static magnitude at its reference node is below ``SMALL_SHARE`` of the
governing moment is *small*: its DAF and FDAF are reported as dynamic increments in kN m/m
(total minus static) and never compared with the code factor. This module owns the rule and the
increments; it reads only the public ``stats/`` tables.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from campaign.columns import MOMENTS, PLANE_MOMENTS
from campaign.columns import scenario_columns as scenario_keys
from campaign.report.options import SMALL_SHARE

FAMILIES = {"mx_sag": "m_x", "mx_hog": "m_x", "my_sag": "m_y", "my_hog": "m_y",
            "mxy_pos": "m_xy", "mxy_neg": "m_xy", "mn_sag": "m_n", "mn_hog": "m_n",
            "mnt_pos": "m_nt", "mnt_neg": "m_nt"}
"""Moment type -> family (its moment component)."""
SENSE = {m: sign for m, (_, sign) in {**MOMENTS, **PLANE_MOMENTS}.items()}
"""Moment type -> its sense (+1 sagging / positive, -1 hogging / negative)."""


def _keys(frame: pd.DataFrame) -> list[str]:
    """Scenario key columns of a table."""
    return scenario_keys(frame.columns)


def static_shares(factors: pd.DataFrame, small_share: float = SMALL_SHARE) -> pd.DataFrame:
    """Static magnitude of every moment type (and orientation) against its family's governing one.

    Parameters
    ----------
    factors : DataFrame
        The ``factors`` stats table (one row per crossing, moment type and theta).
    small_share : float
        Threshold share (-), 0 < small_share < 1.

    Returns
    -------
    DataFrame
        Scenario keys, ``moment``, ``theta`` (NaN: envelope type or over all orientations),
        ``family``, ``static_max`` (signed, kN m/m, at the reference node), ``governing``
        (kN m/m, > 0), ``share`` (-) and ``small`` (bool).
    """
    keys = _keys(factors)
    f = factors[factors["moment"].isin(list(FAMILIES))]
    rows = f.drop_duplicates([*keys, "moment", "theta"])[[*keys, "moment", "theta", "static_max"]]
    rows = rows.assign(family=rows["moment"].map(FAMILIES), mag=rows["static_max"].abs())
    over_deck = rows[rows["theta"].isna()]
    gov = over_deck.groupby([*keys, "family"], dropna=False, observed=True)["mag"].max()
    rows = rows.merge(gov.rename("governing").reset_index(), on=[*keys, "family"], how="left")
    with np.errstate(divide="ignore", invalid="ignore"):
        share = (rows["mag"] / rows["governing"]).where(rows["governing"] > 0, 0.0)
    rows = rows.assign(share=share.fillna(0.0), small=share.fillna(0.0) < small_share)
    return rows.drop(columns="mag").reset_index(drop=True)


def increments(summary: pd.DataFrame, shares: pd.DataFrame) -> pd.DataFrame:
    """Dynamic increments (kN m/m) per scenario, moment type and theta, from the stats summary.

    The FDAF's increment is the largest total magnitude over the deck minus the static magnitude
    at the reference node, Delta = sense (total_max - static_max) per crossing; the DAF's is the
    same at the reference node, (daf_ref - 1) |static_max|. Both are affine in a summarised
    quantity, so their mean, percentiles and bootstrap CI follow exactly from the summary's (a
    negative sense swaps the 5th and 95th percentiles and the CI bounds).

    Returns
    -------
    DataFrame
        Keys, ``moment``, ``theta``, ``n``, ``inc_mean``, ``inc_p5``, ``inc_p95``,
        ``inc_ci_low``, ``inc_ci_high`` (FDAF's increment) and ``ref_inc_mean``,
        ``ref_inc_p95`` (DAF's increment at the reference node), kN m/m.
    """
    on = [*_keys(summary), "moment", "theta"]
    base = shares[[*on, "static_max"]]
    tot = summary[summary["quantity"] == "total_max"].merge(base, on=on, how="inner")
    s, ref = tot["moment"].map(SENSE).to_numpy(float), tot["static_max"].to_numpy(float)
    pos = s > 0

    def flip(lo: str, hi: str) -> tuple[np.ndarray, np.ndarray]:
        a, b = tot[lo].to_numpy(float), tot[hi].to_numpy(float)
        return s * (np.where(pos, a, b) - ref), s * (np.where(pos, b, a) - ref)

    p5, p95 = flip("p5", "p95")
    ci_low, ci_high = flip("ci_low", "ci_high")
    out = tot[[*on, "n"]].assign(inc_mean=s * (tot["mean"].to_numpy(float) - ref), inc_p5=p5,
                                 inc_p95=p95, inc_ci_low=ci_low, inc_ci_high=ci_high)
    daf = summary[summary["quantity"] == "daf_ref"].merge(base, on=on, how="inner")
    mag = daf["static_max"].abs()
    daf = daf[on].assign(ref_inc_mean=(daf["mean"] - 1.0) * mag,
                         ref_inc_p95=(daf["p95"] - 1.0) * mag)
    return out.merge(daf, on=on, how="left")
