"""The report's view of the parameters a campaign varies: DAF and FDAF against every swept key
(numeric keys on an axis, categorical ones as categories), against every random parameter
(per-crossing scatter with a least-squares trend), and Spearman rank correlations between each
random parameter and the factors.

The random values are the job table's ``draws`` (dotted key -> value), joined to the
per-crossing factor rows on ``job_id``. Factors are dimensionless; a key's unit is that of its
parameter field (:func:`campaign.columns.key_unit`).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from campaign.columns import is_swept_column, key_label
from campaign.report.figures import panel_grid, series_colours
from campaign.report.findings import scenario_label
from campaign.report.summary_table import (
    LABELS,
    SUMMARY_MOMENTS,
    present_moments,
    scenario_columns,
    varying_columns,
)

QUANTITIES = {"fdaf": "FDAF", "daf_ref": "DAF at the reference node"}
"""Per-crossing factors shown against the parameters (column -> name)."""
CORRELATION_COLUMNS = ("quantity", "moment", "parameter", "n", "spearman_rho", "p_value")
"""Columns of the rank-correlation table."""
MIN_PAIRS = 3
"""Fewest (value, factor) pairs for a rank correlation (fewer: rho and p-value blank)."""


def numeric(values: pd.Series) -> bool:
    """True when a key's values are numbers (an axis), False for categories."""
    return bool(pd.api.types.is_numeric_dtype(values.dropna().infer_objects()))


def swept_keys(frame: pd.DataFrame) -> list[str]:
    """The swept keys (dotted names) of a table that take more than one value."""
    return [c for c in scenario_columns(frame) if is_swept_column(c)
            and frame[c].nunique(dropna=True) > 1]


def _over_theta(summary: pd.DataFrame, quantity: str) -> pd.DataFrame:
    """Summary rows of one factor over theta, of the summary moment types."""
    return summary[summary["theta"].isna() & (summary["quantity"] == quantity)
                   & summary["moment"].isin(SUMMARY_MOMENTS)]


def key_figure(summary: pd.DataFrame, key: str, quantity: str, code_factor: float) -> Figure:
    """Mean factor against swept ``key``, one panel per moment type, one series per value of
    the other varying keys (path, speed, each category of a categorical key): the mean over
    seeds with its bootstrap 95 % CI (dark band or bar) and the 5-95 % percentiles of the
    crossings (light), the code factor dashed red. A numeric key is an axis; a categorical
    key puts its categories side by side."""
    s = _over_theta(summary, quantity)
    moments = present_moments(s)
    lines = [k for k in varying_columns(s) if k != key and s[k].nunique(dropna=False) > 1]
    if not lines:
        lines = ["path"]
    groups = list(s.groupby(lines, dropna=False, sort=True, observed=True))
    colour = dict(zip((k if isinstance(k, tuple) else (k,) for k, _ in groups),
                      series_colours(len(groups)), strict=True))
    is_num = numeric(s[key])
    cats = sorted(s[key].dropna().astype(str).unique()) if not is_num else []
    fig, axes = panel_grid(len(moments), constrained=True)  # the legend is outside the panels
    for ax, m in zip(axes, moments, strict=False):
        for i, (k, g) in enumerate(s[s["moment"] == m].groupby(lines, dropna=False, sort=True,
                                                               observed=True)):
            c = colour[k if isinstance(k, tuple) else (k,)]
            if is_num:
                g = g.sort_values(key)
                v = g[key].to_numpy(float)
                ax.plot(v, g["mean"], "o-", color=c)
                ax.fill_between(v, g["ci_low"], g["ci_high"], color=c, alpha=0.35)
                ax.fill_between(v, g["p5"], g["p95"], color=c, alpha=0.12)
            else:
                v = g[key].astype(str).map(cats.index).to_numpy(float) + 0.08 * i
                mean = g["mean"].to_numpy(float)
                ax.vlines(v, g["p5"], g["p95"], color=c, alpha=0.3, lw=6)
                # the interval drawn from its ends: a bootstrap interval of a sample of equal
                # values can miss its mean by round-off, which an error bar would refuse
                ax.vlines(v, g["ci_low"], g["ci_high"], color=c, lw=1.5)
                ax.plot(v, mean, "o", color=c)
        if not is_num:
            ax.set_xticks(range(len(cats)), cats, rotation=20, fontsize=7)
        ax.axhline(code_factor, color="r", ls="--", lw=1)
        ax.set(title=LABELS[m], xlabel=key_label(key), ylabel=QUANTITIES[quantity])
    labels = [scenario_label(dict(zip(lines, k, strict=True)), lines) for k in colour]
    fig.legend([Line2D([], [], color=c, marker="o") for c in colour.values()], labels,
               fontsize=6, loc="outside right upper")
    fig.suptitle(f"{QUANTITIES[quantity]} vs {key}: mean, 95 % CI of the mean (dark), 5-95 % "
                 f"of the crossings (light); red dashed: code factor {code_factor:g}")
    return fig


def random_keys(jobs: pd.DataFrame) -> list[str]:
    """The random parameters of a job table (keys of its ``draws``), sorted."""
    if "draws" not in jobs:
        return []
    keys = {k for d in jobs["draws"] if isinstance(d, dict) for k in d}
    return sorted(keys)


def drawn_factors(factors: pd.DataFrame, jobs: pd.DataFrame) -> pd.DataFrame:
    """The per-crossing factor rows over theta of the summary moment types, with one column
    per random parameter (its drawn value, joined on ``job_id``)."""
    keys = random_keys(jobs)
    if not keys:  # an empty frame of its own (a view would keep a filtered copy alive)
        return factors.iloc[:0].copy()
    f = factors[factors["theta"].isna() & factors["moment"].isin(SUMMARY_MOMENTS)]
    if f.empty:
        return f.iloc[:0].copy()
    draws = jobs[["job_id", "draws"]].dropna(subset=["draws"])
    values = pd.DataFrame({"job_id": draws["job_id"],
                           **{k: [d.get(k) for d in draws["draws"]] for k in keys}})
    # a drawn speed is the crossing's: it replaces the scenario's speed column
    return f.drop(columns=[k for k in keys if k in f]).merge(values, on="job_id", how="inner")


def rank_correlations(drawn: pd.DataFrame, keys: list[str]) -> pd.DataFrame:
    """Spearman's rank correlation of each factor (``QUANTITIES``) with each numeric random
    parameter, per moment type, over all crossings: n pairs, rho and its two-sided p-value
    (:func:`scipy.stats.spearmanr`; blank for fewer than ``MIN_PAIRS`` pairs or a constant)."""
    rows = []
    for q in QUANTITIES:
        for m in present_moments(drawn):
            g = drawn[drawn["moment"] == m]
            for k in keys:
                if not numeric(g[k]):
                    continue
                x, y = g[k].to_numpy(float), g[q].to_numpy(float)
                ok = np.isfinite(x) & np.isfinite(y)
                rho = p = np.nan
                if ok.sum() >= MIN_PAIRS and np.ptp(x[ok]) > 0 and np.ptp(y[ok]) > 0:
                    from scipy.stats import spearmanr  # only a store with random draws

                    res = spearmanr(x[ok], y[ok])
                    rho, p = float(res.statistic), float(res.pvalue)
                rows.append(dict(zip(CORRELATION_COLUMNS, (q, m, k, int(ok.sum()), rho, p),
                                     strict=True)))
    return pd.DataFrame(rows, columns=list(CORRELATION_COLUMNS))


def random_figure(drawn: pd.DataFrame, key: str, quantity: str, code_factor: float,
                  correlations: pd.DataFrame) -> Figure:
    """Per-crossing factor against random parameter ``key``, one panel per moment type:
    points (one per crossing), the least-squares line through them, the code factor dashed
    red, Spearman's rho and its p-value in each panel's title."""
    moments = present_moments(drawn)
    fig, axes = panel_grid(len(moments), title_lines=2)
    for ax, m in zip(axes, moments, strict=False):
        g = drawn[drawn["moment"] == m]
        x, y = g[key].to_numpy(float), g[quantity].to_numpy(float)
        ok = np.isfinite(x) & np.isfinite(y)
        ax.plot(x[ok], y[ok], "o", ms=3, alpha=0.6)
        if ok.sum() >= 2 and np.ptp(x[ok]) > 0:
            slope, icept = np.polyfit(x[ok], y[ok], 1)
            xs = np.array([x[ok].min(), x[ok].max()])
            ax.plot(xs, icept + slope * xs, "k-", lw=1)
        ax.axhline(code_factor, color="r", ls="--", lw=1)
        c = correlations[(correlations["quantity"] == quantity)
                         & (correlations["moment"] == m) & (correlations["parameter"] == key)]
        rho = c["spearman_rho"].iloc[0] if len(c) else np.nan
        p = c["p_value"].iloc[0] if len(c) else np.nan
        ax.set(title=f"{LABELS[m]}\nrho = {rho:.2f}, p = {p:.2g}", xlabel=key_label(key),
               ylabel=QUANTITIES[quantity])
        ax.title.set_fontsize(8)
    fig.suptitle(f"{QUANTITIES[quantity]} of every crossing vs {key}; line: least-squares "
                 f"trend; red dashed: code factor {code_factor:g}")
    return fig
