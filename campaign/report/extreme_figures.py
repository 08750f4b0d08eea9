"""The report's extreme-value parts: probability plots of the per-crossing FDAF with the fitted
Gumbel and GEV distributions, and the table of characteristic values (the ``extremes`` table of
:mod:`campaign.analysis.extreme_values`).

The probability plot has the Gumbel reduced variate -ln(-ln F) on x, so a Gumbel distribution is
a straight line and a GEV a curve (bending down for a bounded upper tail, shape c > 0); the
crossings are drawn at Gringorten's plotting positions F_i = (i - 0.44) / (n + 0.12), the
unbiased choice for Gumbel samples (Gringorten 1963, J. Geophys. Res. 68(3), 813-814).
Figures use matplotlib's object API (no pyplot).
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from campaign.analysis.extreme_values import EV_MOMENTS, PROBABILITIES, fitted_ppf
from campaign.report.figures import fixed_margins
from campaign.report.findings import swept_label
from campaign.report.summary_table import LABELS, scenario_columns, varying_columns
from campaign.stats.stats_tables import StatsTables

GRINGORTEN = (0.44, 0.12)
"""Plotting position F_i = (i - a) / (n + b), i = 1..n."""
FIT_STYLES = {"gumbel": ("C0", "-"), "gev": ("C3", "--")}
VALUE_COLUMNS = ("p95", "p95_low", "p95_high", "p99", "p99_low", "p99_high")

EXTREMES_CSV = "extremes.csv"
"""The characteristic values of the extreme-value fits (:func:`extremes_table`), beside the
report."""


def reduced_variate(p: np.ndarray) -> np.ndarray:
    """Gumbel reduced variate -ln(-ln p) of non-exceedance probabilities."""
    return -np.log(-np.log(np.asarray(p, float)))


def plotting_positions(n: int) -> np.ndarray:
    """Gringorten's plotting positions of the sorted values 1..n."""
    a, b = GRINGORTEN
    return (np.arange(1, n + 1) - a) / (n + b)


def _fits(extremes: pd.DataFrame) -> dict[str, dict[str, float]]:
    """Method -> fitted parameters of one scenario and moment."""
    return {r["method"]: {k: r[k] for k in ("shape", "loc", "scale", "ad")}
            for _, r in extremes.iterrows() if r["method"] in FIT_STYLES}


def probability_panel(ax: Axes, sample: np.ndarray, extremes: pd.DataFrame, title: str) -> None:
    """One moment type: the sorted FDAF at its plotting positions and each fitted distribution.

    Parameters
    ----------
    ax : Axes
    sample : ndarray
        Per-crossing FDAF (NaN left out).
    extremes : DataFrame
        The ``extremes`` rows of this scenario and moment type.
    title : str
    """
    x = np.sort(sample[np.isfinite(sample)])
    f = plotting_positions(x.size)
    ax.plot(reduced_variate(f), x, "k.", ms=3, label=f"crossings (n = {x.size})")
    grid = np.linspace(min(f[0], 0.01), max(f[-1], 0.995), 200)
    for method, p in _fits(extremes).items():
        if not np.isfinite(p["scale"]):
            continue
        colour, style = FIT_STYLES[method]
        ax.plot(reduced_variate(grid), fitted_ppf(method, p, grid), color=colour, ls=style,
                label=f"{method.upper() if method == 'gev' else method.title()}, "
                      f"A² {p['ad']:.2f}")
    for q in PROBABILITIES:
        ax.axvline(reduced_variate(q), color="0.6", lw=0.8, ls=":")
        ax.annotate(f"{100 * q:g} %", (reduced_variate(q), 0.02), xycoords=("data", "axes "
                    "fraction"), fontsize=6, rotation=90, color="0.4")
    ax.set(title=title, xlabel="-ln(-ln F)", ylabel="FDAF")
    ax.legend(fontsize=6, loc="upper left")  # "best" searched every point: slow


def _scenario_title(scen: dict, cols: list[str]) -> str:
    """'path 1, 20 m/s' and any varying sweep value."""
    unit = {"speed": " m/s", "damping_ratio": " damping", "road_class": ""}
    parts = [f"path {scen[c]}" if c == "path" else swept_label(c, scen[c]) if c not in unit else
             (f"{scen[c]:g}{unit[c]}" if isinstance(scen[c], float) else f"class {scen[c]}")
             for c in cols]
    return ", ".join(parts)


def probability_figure(factors: pd.DataFrame, extremes: pd.DataFrame, scenario: dict,
                       title: str) -> Figure:
    """Probability plots of one scenario, one panel per fitted moment type.

    Parameters
    ----------
    factors, extremes : DataFrame
        The ``factors`` and ``extremes`` tables (all scenarios, or this one's rows).
    scenario : dict
        Scenario key values selecting the rows.
    title : str
    """
    sel_f, sel_e = _select(factors, scenario), _select(extremes, scenario)
    f = factors[sel_f & factors["theta"].isna()]
    moments = [m for m in EV_MOMENTS if m in set(extremes.loc[sel_e, "moment"])
               and extremes.loc[sel_e & (extremes["moment"] == m), "n"].max() > 0]
    n_col = min(5, max(1, len(moments)))
    n_row = -(-len(moments) // n_col) or 1
    fig = Figure(figsize=(3.4 * n_col, 3.0 * n_row))
    fixed_margins(fig, n_row, n_col, (0.75, 0.1, 0.5, 0.6), (0.8, 0.75))
    axes = np.atleast_1d(fig.subplots(n_row, n_col, squeeze=False).ravel())
    for ax, m in zip(axes, moments, strict=False):
        sample = f.loc[f["moment"] == m, "fdaf"].to_numpy(float)
        probability_panel(ax, sample, extremes[sel_e & (extremes["moment"] == m)], LABELS[m])
    for ax in axes[len(moments):]:
        ax.set_visible(False)
    fig.suptitle(title)
    return fig


def _select(frame: pd.DataFrame, scenario: dict) -> pd.Series:
    """Rows of one scenario (NaN keys match NaN)."""
    sel = pd.Series(True, index=frame.index)
    for k, v in scenario.items():
        col = frame[k]
        sel &= col.isna() if pd.isna(v) else (col == v)
    return sel


def extreme_figures(stats: StatsTables) -> list[tuple[str, str, Callable[[], Figure]]]:
    """(file name, caption, draw): one probability plot per scenario; ``draw()`` makes the
    figure from that scenario's rows only (a picklable partial)."""
    ext = stats.extremes
    if ext.empty:
        return []
    keys, show = scenario_columns(ext), varying_columns(ext)
    out = []
    for key, _ in ext.groupby(keys, dropna=False, sort=True, observed=True):
        scen = dict(zip(keys, key, strict=True))
        slug = "_".join(f"{scen[c]:g}" if isinstance(scen[c], float) else str(scen[c])
                        for c in show)
        slug = "".join(ch if ch.isalnum() or ch in "._-" else "-" for ch in slug)
        where = _scenario_title(scen, show)
        f = stats.factors[_select(stats.factors, scen) & stats.factors["theta"].isna()
                          & stats.factors["moment"].isin(EV_MOMENTS)]
        f = f[[*keys, "moment", "theta", "fdaf"]]  # what the plot draws: the recipe travels
        e = ext[_select(ext, scen)]
        out.append((f"extremes_{slug}.png",
                    f"FDAF probability plot with Gumbel and GEV fits, {where}",
                    partial(probability_figure, f, e, scen,
                            f"FDAF on a Gumbel probability plot, {where}")))
    return out


def extremes_table(stats: StatsTables, moments: tuple[str, ...] | None = None) -> pd.DataFrame:
    """Characteristic FDAF per scenario and moment type, methods side by side.

    Returns
    -------
    DataFrame
        Scenario keys (those that vary, and path and speed), ``moment``, ``n``, and per method
        (``empirical``, ``gumbel``, ``gev``) ``<method>_p95``, ``<method>_p95_low``, ...,
        ``<method>_p99_high``; the fits' Anderson-Darling ``<method>_ad`` and the GEV ``shape``.
    """
    ext = stats.extremes
    if ext.empty:
        return pd.DataFrame()
    ext = ext[ext["moment"].isin(moments or EV_MOMENTS)]
    show = varying_columns(ext)
    index = [*show, "moment"]
    wide = ext.pivot_table(index=index, columns="method", values=[*VALUE_COLUMNS, "ad"],
                           dropna=False, observed=True, sort=False)
    wide.columns = [f"{method}_{value}" for value, method in wide.columns]
    cols = [f"{m}_{v}" for m in ("empirical", "gumbel", "gev") for v in VALUE_COLUMNS]
    cols += ["gumbel_ad", "gev_ad"]
    extra = ext[ext["method"] == "gev"].set_index(index)[["n", "shape"]]
    table = extra.join(wide[[c for c in cols if c in wide.columns]]).reset_index()
    order = {m: i for i, m in enumerate(EV_MOMENTS)}
    table = table.assign(_o=table["moment"].map(order)).sort_values([*show, "_o"])
    return table.drop(columns="_o").reset_index(drop=True)

