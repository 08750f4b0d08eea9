"""The report's "Assessment" section: rating factors on every plane with the code's and the
campaign's dynamic allowance, the longitudinal/transverse-only check beside them, a map and a
theta sweep of the governing scenario, and the probability that a crossing exceeds the capacity.

The section reads the small tables the statistics made for it: ``assessment_governing`` (per
scenario and traffic action, the governing rating factor), ``assessment_figures`` (what its two
figures draw) and ``assessment_exceedance`` (per scenario, the fitted probabilities), never the
row per node, plane and face of ``assessment``; the report's process imports no scipy.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
from matplotlib.figure import Figure

from campaign.analysis.rating import RF_ACTIONS, factor_set
from campaign.columns import scenario_columns
from campaign.config.assessment_block import AssessmentConfig
from campaign.report import page
from campaign.report.findings import scenario_label
from campaign.report.groups import ReportFigure

ACTIONS = dict(zip(RF_ACTIONS, ("code allowance", "campaign FDAF", "characteristic total"),
                   strict=True))
"""The three traffic actions of a rating factor and their labels."""


def governing(path: Path) -> pd.DataFrame:
    """``assessment_governing.parquet`` (per scenario and action the smallest RF, where it is,
    and the smallest over the planes 0 and 90 degrees), in scenario and action order."""
    frame = pd.read_parquet(path)
    keys = scenario_columns(frame.columns)
    order = {a: i for i, a in enumerate(ACTIONS)}
    return frame.sort_values([*keys, "action"], key=lambda c: c.map(order) if c.name ==
                             "action" else c, ignore_index=True)


def figure_rows(path: Path, keys: dict) -> pd.DataFrame:
    """One scenario's rows of ``assessment_figures.parquet`` (small: a row per node and per
    plane)."""
    frame = pd.read_parquet(path)
    mask = np.ones(len(frame), dtype=bool)
    for k, v in keys.items():
        mask &= (frame[k].isna() if pd.isna(v) else frame[k] == v).to_numpy()
    return frame[mask]


MAP_FIGURE, THETA_FIGURE = "assessment_rf_map.png", "assessment_rf_theta.png"
"""The section's two figures (drawn with the report's, embedded in the section)."""


def draw_rf_map(low: pd.DataFrame, where: dict) -> Figure:
    """The smallest RF (campaign FDAF) over theta and faces at every node (``low``: ``x``,
    ``y``, ``rf_campaign``), the governing node (``where``: ``x``, ``y``) starred."""
    fig = Figure(figsize=(5.6, 4.4), layout="constrained")
    ax = fig.subplots()
    xs, ys = np.unique(low["x"]), np.unique(low["y"])
    grid = low.pivot(index="y", columns="x", values="rf_campaign").reindex(index=ys, columns=xs)
    top = float(np.nanpercentile(grid.to_numpy(), 90)) if np.isfinite(grid.to_numpy()).any() \
        else 1.0
    mesh = ax.pcolormesh(xs, ys, grid.to_numpy(), shading="nearest", cmap="RdYlGn",
                         vmin=0.0, vmax=max(2.0, top))
    ax.plot([where["x"]], [where["y"]], "k*", ms=12)
    ax.set(xlabel="x (m)", ylabel="y (m)", aspect="equal",
           title="smallest RF over θ and faces (campaign FDAF)")
    fig.colorbar(mesh, ax=ax, label="RF (-)")
    return fig


def draw_rf_theta(at: pd.DataFrame, where: dict) -> Figure:
    """The RF of each traffic action against theta (``at``: ``theta`` and the action columns)
    at the governing node and face (``where``: ``x``, ``y``, ``face``)."""
    fig = Figure(figsize=(6.4, 3.6), layout="constrained")
    ax = fig.subplots()
    for col, label in ACTIONS.items():
        ax.plot(at["theta"], at[col], label=label)
    ax.axhline(1.0, color="k", lw=0.8, ls=":")
    values = at[list(ACTIONS)].to_numpy(float)
    if np.isfinite(values).any():  # planes the traffic hardly loads would set the scale
        ax.set_ylim(0.0, min(np.nanmax(values), 4.0 * np.nanmin(values)) * 1.05)
    ax.set(xlabel="θ (degrees)", ylabel="RF (-)", xlim=(0, 180),
           title=f"RF against θ at ({where['x']:g}, {where['y']:g}) m, {where['face']} face")
    ax.legend()
    return fig


def _figures(rows: pd.DataFrame, where: pd.Series) -> tuple[ReportFigure, ...]:
    """The map of the smallest RF (campaign FDAF) over theta and faces at every node, and the RF
    of each action against theta at the governing node and face, as recipes (``rows``: the
    scenario's :func:`figure_rows`)."""
    low = rows.loc[rows["kind"] == "map", ["x", "y", "rf_campaign"]].reset_index(drop=True)
    at = rows[rows["kind"] == "theta"]
    spot = {k: where[k] for k in ("x", "y", "face")}
    return (
        ReportFigure(MAP_FIGURE, "Smallest rating factor (campaign FDAF) over every plane and "
                     "both faces at each node; the star marks the governing node.",
                     partial(draw_rf_map, low, spot)),
        ReportFigure(THETA_FIGURE, "Rating factor against the plane orientation θ at the "
                     "governing node and face, for the three traffic actions (cf. the study's "
                     "Figure 13(b)).", partial(draw_rf_theta, at[["theta", *ACTIONS]], spot)))


@dataclass(frozen=True)
class AssessmentSection:
    """The section: its text and tables around two figures drawn with the report's.

    Attributes
    ----------
    before, after : str
        HTML before and after the figures.
    figures : tuple of ReportFigure
    """

    before: str
    after: str
    figures: tuple[ReportFigure, ...]

    def html(self, pngs: dict[str, bytes]) -> str:
        """The section's HTML with the figures' PNGs (by name)."""
        alt = {MAP_FIGURE: "map of the smallest rating factor",
               THETA_FIGURE: "rating factor against theta"}
        return self.before + "".join(page.figure(pngs[f.name], alt[f.name], f.caption)
                                     for f in self.figures) + self.after


def _sentence(g: pd.DataFrame, block: AssessmentConfig) -> str:
    """The governing result of one scenario in words."""
    code, camp, total = (g.set_index("action").loc[a] for a in ACTIONS)
    return (f"The smallest rating factor is {code['rf']:.2f} at ({code['x']:g}, {code['y']:g}) m "
            f"on the plane θ = {code['theta']:.0f}° ({code['face']} face) with the code's "
            f"allowance {block.code_factor:g}, and {camp['rf']:.2f} (at ({camp['x']:g}, "
            f"{camp['y']:g}) m, θ = {camp['theta']:.0f}°) with the campaign's characteristic "
            f"FDAF {camp['allowance_campaign']:.3f} ({camp['rf_campaign_low']:.2f} with its "
            f"upper confidence bound); the characteristic total moment gives {total['rf']:.2f}. "
            f"A longitudinal/transverse-only check (θ = 0° and 90°) gives {code['rf_axes']:.2f} "
            f"with the code's allowance and {camp['rf_axes']:.2f} with the campaign's.")


def _overall(gov: pd.DataFrame, keys: list[str], block: AssessmentConfig) -> str:
    """The governing result over every scenario, in words."""
    best = {a: gov[gov["action"] == a].sort_values("rf").iloc[0] for a in ACTIONS}
    axes = {a: gov.loc[gov["action"] == a, "rf_axes"].min() for a in ACTIONS}
    code, camp, total = best.values()
    where = lambda r: (f"({r['x']:g}, {r['y']:g}) m on the plane θ = {r['theta']:.0f}° "  # noqa: E731
                       f"({r['face']} face, {scenario_label(r, keys)})")
    return (f"Over the {gov[keys].drop_duplicates().shape[0]} scenarios, the smallest rating "
            f"factor is {code['rf']:.2f} at {where(code)} with the code's allowance "
            f"{block.code_factor:g}, and {camp['rf']:.2f} at {where(camp)} with the campaign's "
            f"characteristic FDAF {camp['allowance_campaign']:.3f}; the characteristic total "
            f"moment gives {total['rf']:.2f}. A longitudinal/transverse-only check (θ = 0° and "
            f"90°) gives {axes['rf_code']:.2f}, {axes['rf_campaign']:.2f} and "
            f"{axes['rf_total']:.2f}.")


def _probability(fits: pd.DataFrame, keys: list[str], block: AssessmentConfig
                 ) -> tuple[str, list[str]]:
    """The table of exceedance probabilities per scenario (the GEV and Gumbel fits of
    ``assessment_exceedance``), and the sentences of the worst scenario and of what the
    probability leaves out."""
    rows, worst = [], None
    n = block.crossings
    for _, g in fits.groupby(keys, dropna=False, sort=True, observed=True):
        e, gum = (g[g["method"] == m].iloc[0] for m in ("gev", "gumbel"))
        label = scenario_label(e, keys)
        rows.append([label, int(e["n_crossings"]), f"{e['margin_min']:.3f}", f"{e['p']:.2e}",
                     f"[{e['p_low']:.2e}, {e['p_high']:.2e}]", f"{e['p_n']:.2e}",
                     f"{e['margin_bound']:.2f}", f"{gum['p']:.2e}", f"{gum['p_n']:.2e}",
                     f"{gum['beta']:.2f}"])
        rank = (e["p"], gum["p"], -e["margin_min"])
        if worst is None or rank > worst[0]:
            worst = (rank, label, e, gum)
    head = ["Scenario", "Crossings", "Smallest margin", "p one crossing (GEV)", "its 95 % CI",
            f"p over {n:.3g} (GEV)", "GEV's smallest margin", "p one crossing (Gumbel)",
            f"p over {n:.3g} (Gumbel)", "β one crossing (Gumbel)"]
    text = []
    if worst is not None:
        _, label, e, gum = worst
        bound = (f"; the fitted GEV of the negated margins is bounded, no crossing's margin "
                 f"below {e['margin_bound']:.2f}" if np.isfinite(e["margin_bound"]) else "")
        text.append(
            f"The probability that one crossing exceeds the capacity (its smallest margin "
            f"(m_n* − m_G,n) / m_Q,n over the deck and every plane below 1) is largest in "
            f"scenario {label}: {e['p']:.2e} [{e['p_low']:.2e}, {e['p_high']:.2e}] from a GEV "
            f"fit by L-moments, {e['p_n']:.2e} over {n:.3g} crossings (β = {e['beta']:.2f} "
            f"per crossing){bound}. The unbounded Gumbel fit gives {gum['p']:.2e} per crossing "
            f"[{gum['p_low']:.2e}, {gum['p_high']:.2e}], {gum['p_n']:.2e} over {n:.3g} "
            f"crossings (β = {gum['beta']:.2f}, {gum['beta_n']:.2f} over them).")
    text.append(
        "What this probability leaves out: the scatter of the resistance (capacities are the "
        "given design values, with their partial factors, not random); the scatter of the "
        "permanent loads; other traffic (one truck crosses, alone, on the simulated roads); "
        "and the extrapolation of the fit beyond the crossings simulated. It is the probability "
        "of the campaign's traffic exceeding a fixed design capacity, not a structural "
        "reliability.")
    return page.table(head, rows, [False] + [True] * 9), text


def assessment_section(stats_dir: Path, block: AssessmentConfig) -> AssessmentSection | None:
    """The section (its figures still to draw), or None when the statistics hold no
    assessment rows."""
    gpath, epath, fpath = (stats_dir / f"assessment_{name}.parquet"
                           for name in ("governing", "exceedance", "figures"))
    if not gpath.is_file() or pq.ParquetFile(gpath).metadata.num_rows == 0:
        return None
    gov = governing(gpath)
    keys = [c for c in gov.columns if c in scenario_columns(gov.columns)]
    f = factor_set(block.factors)
    parts, rows = [], []
    for _, g in gov.groupby(keys, dropna=False, sort=True, observed=True):
        parts.append(page.paragraph(f"{scenario_label(g.iloc[0], keys)}: {_sentence(g, block)}"))
        for _, r in g.iterrows():
            rows.append([scenario_label(r, keys), ACTIONS[r["action"]], f"{r['rf']:.2f}",
                         f"({r['x']:g}, {r['y']:g})", f"{r['theta']:.0f}", r["face"],
                         f"{r['rf_axes']:.2f}", f"{r['theta_axes']:.0f}"])
    head = ["Scenario", "Traffic action", "Smallest RF", "Node (x, y) m", "θ (°)", "Face",
            "RF on θ = 0°/90° only", "its θ (°)"]
    table = page.table(head, rows, [False, False, True, True, True, False, True, True])
    camp = gov[gov["action"] == "rf_campaign"]
    worst = camp.loc[camp["rf"].idxmin()]
    figs = _figures(figure_rows(fpath, {k: worst[k] for k in keys}), worst)
    note = page.paragraph(
        f"RF = (m_n* − γ_G m_G,n) / (γ_Q m_Q,n) on every node, plane θ and face, with "
        f"m_n* = m_x* cos²θ + m_y* sin²θ (the study's equation (10) with m_xy = 0), the "
        f"permanent moments of one static solve under self-weight, {block.surfacing:g} kN/m² of "
        f"surfacing and edge loads {block.edge_loads.y0:g} and {block.edge_loads.y1:g} kN/m, and "
        f"the load factors {f.name} (γ_G {f.dead:g}, surfacing {f.surfacing:g}, γ_Q "
        f"{f.traffic:g}; {f.source}). Traffic actions: the static moment times the code's "
        f"allowance {block.code_factor:g}; the static moment times the {block.quantile:g} "
        "quantile of the campaign's FDAF of m_n (sagging or hogging) over the crossings; the "
        f"{block.quantile:g} quantile of the total moment over the crossings at that node and "
        "plane.")
    prob = ""
    if epath.is_file():
        fits = pd.read_parquet(epath)
        if not fits.empty:
            ptable, text = _probability(fits, keys, block)
            prob = "".join(page.paragraph(t) for t in text) + ptable
    lead = page.paragraph(_overall(gov, keys, block))
    per = page.details("The governing result of each scenario", "".join(parts))
    return AssessmentSection(lead + per + table + note, prob, figs)
