"""The report's figures, grouped by the question they answer, each with a caption that says what is
plotted, for which scenario, in which units and what the bands mean.

Groups: where on the deck the moments are largest (contour maps), on which planes they act
(orientation curves), how much the dynamics amplify them (DAF/FDAF distributions), and how large
the rare crossings are: that group comes from :mod:`campaign.report.extreme_figures`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from functools import partial

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from campaign.columns import PLANE_MOMENTS, is_swept_column, key_unit
from campaign.report import parameters
from campaign.report.deck_outline import DeckOutline, scenario_deck
from campaign.report.extreme_figures import EXTREMES_CSV, extreme_figures
from campaign.report.figures import (
    DESIGN_PANELS,
    QUANTITY_NAMES,
    contour_figure,
    daf_box_figure,
    daf_speed_figure,
    fdaf_theta_figure,
    increment_figure,
    theta_figure,
)
from campaign.report.findings import scenario_label, swept_label
from campaign.report.summary_table import (
    LABELS,
    SUMMARY_MOMENTS,
    scenario_columns,
    varying_columns,
)
from campaign.report.trend_figures import (
    chosen_context,
    other_keys_of,
    sweep_quantities,
    trend_group,
)
from campaign.stats.stats_tables import StatsTables
from campaign.store.store import Store

STUDY_SPEED = 20.0
"""Speed (m/s) of the contour maps: the scenario speed nearest to it (the study's Figs 6-8)."""
DECK = ("x along the span from the first support and y across the deck from the edge the truck "
        "is nearer to, both in m; colours in kN m/m")


@dataclass(frozen=True)
class ReportFigure:
    """One figure: PNG file name, caption (plain text) and how to draw it.

    ``draw`` is a picklable call (a :func:`functools.partial` of a module-level function and
    the figure's own data) that returns the matplotlib figure, so figures are drawn one at a
    time, in this process or in worker processes (:func:`campaign.report.render.render_all`).
    """

    name: str
    caption: str
    draw: Callable[[], Figure]


@dataclass(frozen=True)
class FigureGroup:
    """Figures that answer one question."""

    question: str
    figures: tuple[ReportFigure, ...]


@dataclass(frozen=True, eq=False)
class FigureContext:
    """What the figures are drawn from.

    Attributes
    ----------
    store : Store
    stats : StatsTables
    shares : DataFrame
        :func:`campaign.report.small.static_shares` of the factors.
    increments : DataFrame
        :func:`campaign.report.small.increments`.
    code_factor, small_share : float
    design_quantile : float or None
    n_seeds : int
        Most crossings of a scenario.
    offsets : dict[str, float]
        Path label -> vehicle centreline offset from the bridge centreline (m).
    drawn : DataFrame or None
        :func:`campaign.report.parameters.drawn_factors` (None or empty: no random parameter).
    correlations : DataFrame or None
        :func:`campaign.report.parameters.rank_correlations` of ``drawn``.
    findings : DataFrame or None
        The findings table (for the trend of a sweep, :mod:`campaign.report.trend`).
    chosen : DataFrame or None
        Scenario keys of the scenarios whose maps, orientation curves and probability plots
        are drawn (None: every scenario).
    """

    store: Store
    stats: StatsTables
    shares: pd.DataFrame
    increments: pd.DataFrame
    code_factor: float
    small_share: float
    design_quantile: float | None
    n_seeds: int
    offsets: dict[str, float]
    drawn: pd.DataFrame | None = None
    correlations: pd.DataFrame | None = None
    findings: pd.DataFrame | None = None
    chosen: pd.DataFrame | None = None


def _frames(frame: pd.DataFrame, keys: list[str]) -> Iterator[tuple[dict, pd.DataFrame]]:
    """(key dict, rows) per scenario of a table."""
    for key, g in frame.groupby(keys, dropna=False, sort=True, observed=True):
        yield dict(zip(keys, key, strict=True)), g


def _slug(scen: dict, cols: list[str]) -> str:
    """File-name part for a scenario: its values of ``cols`` (the keys that vary)."""
    text = "_".join(f"{scen[c]:g}" if isinstance(scen[c], float) else str(scen[c])
                    for c in cols if c in scen)
    return "".join(ch if ch.isalnum() or ch in "._-" else "-" for ch in text)


def _matching(frame: pd.DataFrame, scen: dict) -> pd.DataFrame:
    """Rows of ``frame`` that agree with ``scen`` on the keys ``frame`` has (an empty frame
    with the critical-point columns when ``frame`` has no rows, e.g. no shared static job)."""
    if frame.empty:
        return pd.DataFrame(columns=["moment", "label", "theta", "value"])
    sel = np.ones(len(frame), dtype=bool)
    for k, v in scen.items():
        if k in frame:
            sel &= (frame[k] == v).to_numpy() | (pd.isna(v) & frame[k].isna().to_numpy())
    return frame[sel]


def _path(ctx: FigureContext, scen: dict) -> str:
    """Path name with its offset."""
    off = ctx.offsets.get(str(scen["path"]))
    where = f" (vehicle centreline {off:g} m from the bridge centreline)" if off is not None else ""
    return f"path {scen['path']}{where}"


def _over_seeds(ctx: FigureContext) -> str:
    """How the design moments are taken over the seeds."""
    if ctx.design_quantile is None:
        return f"the envelope over the {ctx.n_seeds} crossings"
    return (f"the {ctx.design_quantile:g} quantile over the {ctx.n_seeds} crossings (of the "
            f"maxima; the {1 - ctx.design_quantile:g} quantile of the minima)")


def _deck(ctx: FigureContext, scen: dict) -> DeckOutline | None:
    """The scenario's deck outline and support lines (from the store's config)."""
    return scenario_deck(ctx.store.meta().get("config", {}).get("bridge", {}), scen)


def _static_maps(ctx: FigureContext) -> list[ReportFigure]:
    """Static envelopes per path (and bridge variant)."""
    jobs = ctx.store.jobs()
    ids = set(jobs.loc[jobs["kind"] == "static", "job_id"]) if "kind" in jobs else set()
    if not ids:
        return []  # crossings with their own statics only: no static job of a path
    env = ctx.store.envelopes(filters=[("kind", "==", "static")])
    env = env[env["job_id"].isin(ids)]  # not the own statics of crossings
    keys = [k for k in ("path", "damping_ratio") if k in env] + [
        k for k in scenario_columns(env) if is_swept_column(k) and env[k].notna().any()]
    show = varying_columns(ctx.stats.design)
    out = []
    for scen, g in _frames(env, keys):
        swept = [k for k in show if is_swept_column(k) and k in scen]
        extra = "".join(f", {swept_label(k, scen[k])}" for k in swept)
        out.append(ReportFigure(
            f"static_{_slug(scen, show)}.png",
            f"Static envelopes, {_path(ctx, scen)}{extra}: at every node the largest (top row) "
            "and smallest (bottom row) m_x, m_y and m_xy over all positions of the vehicle with "
            f"its static wheel loads; {DECK}.",
            partial(contour_figure, g, f"Static envelopes (kN m/m), path {scen['path']}{extra}",
                    deck=_deck(ctx, scen))))
    return out


def _total_maps(ctx: FigureContext) -> list[ReportFigure]:
    """Total and Wood-Armer design envelopes per scenario at the map speed."""
    design = ctx.stats.design
    keys, show = scenario_columns(design), varying_columns(design)
    speeds = design["speed"].unique()
    v_map = speeds[np.argmin(np.abs(speeds - STUDY_SPEED))]
    totals, designs = [], []
    for scen, g in _frames(design[design["speed"] == v_map], keys):
        label, slug = scenario_label(scen, show), _slug(scen, show)
        totals.append(ReportFigure(
            f"total_{slug}.png",
            f"Total envelopes, {_path(ctx, scen)}, {scen['speed']:g} m/s: at every node the "
            f"largest (top row) and smallest (bottom row) total m_x, m_y and m_xy, "
            f"{_over_seeds(ctx)}; {DECK}.",
            partial(contour_figure, g, f"Total envelopes (kN m/m), {label}",
                    deck=_deck(ctx, scen))))
        designs.append(ReportFigure(
            f"design_{slug}.png",
            f"Wood-Armer design moments for orthogonal x/y reinforcement, {_path(ctx, scen)}, "
            f"{scen['speed']:g} m/s: bottom steel m_x*, m_y* (sagging, >= 0, top row) and top "
            "steel (hogging, <= 0, bottom row), computed at every time step from the "
            f"simultaneous m_x, m_y, m_xy and enveloped over each crossing, then "
            f"{_over_seeds(ctx)}; {DECK}.",
            partial(contour_figure, g, f"Wood-Armer design moments (kN m/m), {label}",
                    DESIGN_PANELS, deck=_deck(ctx, scen))))
    return totals + designs


def deck_group(ctx: FigureContext) -> FigureGroup | None:
    """Contour maps over the deck (the study's Figs 6-8); none for a beam."""
    design = ctx.stats.design
    if "y" not in design or design["y"].nunique() < 2:
        return None
    return FigureGroup("Where on the deck are the moments largest?",
                       tuple(_static_maps(ctx) + _total_maps(ctx)))


def _masked(ctx: FigureContext, summary: pd.DataFrame) -> pd.DataFrame:
    """Per-theta summary rows with mean and CI blanked where the moment is small."""
    on = [*scenario_columns(summary), "moment", "theta"]
    s = summary.merge(ctx.shares[[*on, "small"]], on=on, how="left")
    small = s["small"].fillna(False).astype(bool)
    return s.assign(**{c: s[c].mask(small) for c in ("mean", "ci_low", "ci_high")})


def planes_group(ctx: FigureContext) -> FigureGroup | None:
    """Per path: extremes of m_n, m_nt versus theta (the study's Fig. 10) and FDAF versus theta."""
    factors = ctx.stats.factors
    if "mn_sag" not in set(factors["moment"].unique()):
        return None
    show = varying_columns(factors)
    path_keys = [k for k in scenario_columns(factors) if k != "speed"]
    out = []
    # the plane types' envelope rows over theta: what the curves draw (a recipe travels)
    curves = factors[factors["theta"].notna() & factors["moment"].isin(list(PLANE_MOMENTS))]
    for scen, g in _frames(curves, path_keys):
        crit = _matching(ctx.stats.critical, scen)
        slug, where = _slug(scen, show), _path(ctx, scen)
        out.append(ReportFigure(
            f"theta_{slug}.png",
            f"Extremes over the deck versus plane orientation θ, {where}: the largest (Max) and "
            "smallest (Min) m_n and m_nt over all nodes for each θ (deg, from x to the plane's "
            "normal; shown over 0-360°, period 180°), static (solid black) and total over all "
            f"{ctx.n_seeds} crossings at each speed (dashed), kN m/m; red dots: the critical "
            "orientations S1, S2 (sagging), H1, H2 (hogging), T1, T2 (twisting) of the static "
            "case.",
            partial(theta_figure, g, crit,
                    f"Deck extremes vs plane orientation, path {scen['path']}")))
        sg = _matching(ctx.stats.summary, scen)
        out.append(ReportFigure(
            f"fdaf_theta_{slug}.png",
            f"FDAF versus plane orientation θ (deg), {where}, one line per speed: mean over the "
            f"{ctx.n_seeds} crossings; band: bootstrap 95 % confidence interval of the mean; red "
            f"dashed: code factor {ctx.code_factor:g}. Orientations where the static moment is "
            f"below {ctx.small_share:.0%} of its family's governing moment are not drawn (a "
            "ratio of small numbers; see Methods).",
            partial(fdaf_theta_figure, _masked(ctx, sg),
                    f"FDAF of m_n, m_nt vs θ, path {scen['path']}", ctx.code_factor)))
    return FigureGroup("On which planes do the largest moments act?", tuple(out))


def _not_small(ctx: FigureContext, frame: pd.DataFrame) -> pd.DataFrame:
    """Rows over theta of moment types that are not small in their scenario."""
    on = [*scenario_columns(frame), "moment", "theta"]
    s = ctx.shares[ctx.shares["theta"].isna() & ~ctx.shares["small"]]
    return frame[frame["theta"].isna()].merge(s[on], on=on, how="inner")


def _increment_figures(ctx: FigureContext) -> list[ReportFigure]:
    """The dynamic increments of the small moments, if any."""
    on = [*scenario_columns(ctx.increments), "moment", "theta"]
    small = ctx.shares[ctx.shares["theta"].isna() & ctx.shares["small"]]
    inc = ctx.increments.merge(small[on], on=on, how="inner")
    if inc.empty:
        return []
    names = ", ".join(LABELS[m] for m in dict.fromkeys(inc["moment"]))
    return [ReportFigure(
        "increment_small.png",
        f"Dynamic increments of the small moments ({names}; static magnitude below "
        f"{ctx.small_share:.0%} of the family's governing moment) versus speed, one line per "
        "path, kN m/m: the largest total magnitude over the deck minus the static one at the "
        f"reference node; line: mean over the {ctx.n_seeds} crossings, dark band: bootstrap 95 % "
        "confidence interval of the mean, light band: 5th-95th percentile of the crossings. "
        "Not compared with the code factor.",
        partial(increment_figure, inc))]


def _box_rows(factors: pd.DataFrame, quantity: str) -> pd.DataFrame:
    """What a box plot of ``quantity`` draws: the crossings' rows of the summary moment types,
    the scenario keys and that column (a recipe travels to a worker process: at 10^5
    crossings the whole table's rows are 0.2 GB)."""
    f = factors[factors["theta"].isna() & factors["moment"].isin(SUMMARY_MOMENTS)]
    return f[[*scenario_columns(f), "moment", "theta", quantity]]


def amplification_group(ctx: FigureContext) -> FigureGroup:
    """Box plots and speed curves of the FDAF and the DAF at the reference node."""
    factors, summary = _not_small(ctx, ctx.stats.factors), _not_small(ctx, ctx.stats.summary)
    out = []
    for q, name in QUANTITY_NAMES.items():
        out.append(ReportFigure(
            f"speed_{q}.png",
            f"{name} versus speed (m/s), one panel per moment type, one line per path: mean over "
            f"the {ctx.n_seeds} crossings, dark band: bootstrap 95 % confidence interval of the "
            "mean, light band: 5th-95th percentile of the crossings; red dashed: code factor "
            f"{ctx.code_factor:g}; a dot where the 95th percentile stays below it, a red cross "
            "where it does not. Small moments are left out (their increments are below).",
            partial(daf_speed_figure, summary, q, ctx.code_factor)))
    for q, name in QUANTITY_NAMES.items():
        out.append(ReportFigure(
            f"box_{q}.png",
            f"{name} of every crossing, one panel per moment type, one box per scenario "
            "(path/speed in m/s): box from the 25th to the 75th percentile with the median, "
            "whiskers to the furthest crossing within 1.5 times the box height, circles beyond; "
            f"red dashed: code factor {ctx.code_factor:g}. Small moments are left out.",
            partial(daf_box_figure, _box_rows(factors, q), q, ctx.code_factor)))
    return FigureGroup("How much do the dynamics amplify the moments?",
                       tuple(out + _increment_figures(ctx)))


def swept_group(ctx: FigureContext) -> FigureGroup | None:
    """DAF and FDAF against every swept key that varies (none without such a key)."""
    every = _not_small(ctx, ctx.stats.summary)
    out = []
    for key in parameters.swept_keys(every):
        summary = every if ctx.chosen is None else other_keys_of(every, ctx.chosen, key)
        kind = ("on the x axis, one line" if parameters.numeric(summary[key]) else
                "one column of points per category, one series")
        unit = key_unit(key)
        for q, name in sweep_quantities(ctx, parameters.QUANTITIES).items():
            out.append(ReportFigure(
                f"swept_{_slug({'k': key}, ['k'])}_{q}.png",
                f"{name} versus the swept key {key}" + (f" ({unit})" if unit else "") +
                f", one panel per moment type, values of {key} {kind} per value of the other "
                f"varying keys (path, speed, other sweeps): mean over the {ctx.n_seeds} "
                "crossings of each scenario; dark band (or bar): bootstrap 95 % confidence "
                "interval of the mean over seeds; light band: 5th-95th percentile of the "
                f"crossings; red dashed: code factor {ctx.code_factor:g}. {name} is "
                "dimensionless; small moments are left out.",
                partial(parameters.key_figure, summary, key, q, ctx.code_factor)))
    return FigureGroup("How do the factors change with the swept parameters?", tuple(out))


def random_group(ctx: FigureContext) -> FigureGroup | None:
    """Per-crossing DAF and FDAF against each numeric random parameter (scatter and trend)."""
    drawn, corr = ctx.drawn, ctx.correlations
    if drawn is None or drawn.empty or corr is None or corr.empty:
        return None
    kept = _not_small(ctx, ctx.stats.factors)[["job_id", "moment"]].drop_duplicates()
    drawn = drawn.merge(kept, on=["job_id", "moment"], how="inner")
    out = []
    for key in dict.fromkeys(corr["parameter"]):
        unit = key_unit(key)
        for q, name in sweep_quantities(ctx, parameters.QUANTITIES).items():
            out.append(ReportFigure(
                f"random_{_slug({'k': key}, ['k'])}_{q}.png",
                f"{name} of every crossing (one point per crossing, all scenarios) versus its "
                f"drawn value of the random parameter {key}" + (f" ({unit})" if unit else "") +
                ", one panel per moment type; black line: least-squares linear trend; red "
                f"dashed: code factor {ctx.code_factor:g}; panel titles: Spearman's rank "
                "correlation rho and its two-sided p-value (the rank-correlation table). "
                f"{name} is dimensionless; no confidence band (each point is one crossing); "
                "small moments are left out.",
                partial(parameters.random_figure, drawn, key, q, ctx.code_factor, corr)))
    return FigureGroup("How do the factors depend on the random parameters?", tuple(out))


def extremes_group(ctx: FigureContext) -> FigureGroup | None:
    """Rare crossings: per scenario, the per-crossing FDAF on a Gumbel probability plot with the
    fitted Gumbel and GEV distributions (:mod:`campaign.report.extreme_figures`)."""
    caption = ("Per-crossing FDAF (points, one per seed) of the listed moment types on a Gumbel "
               "probability plot (reduced variate -ln(-ln p) against FDAF, dimensionless), with "
               "the fitted Gumbel and GEV distributions (lines) whose 95th and 99th percentiles "
               "and bootstrap confidence intervals are in the extremes table (Full tables; "
               f"{EXTREMES_CSV}).")
    figures = [ReportFigure(name, f"{title}. {caption}", draw)
               for name, title, draw in extreme_figures(ctx.stats)]
    return FigureGroup("How large are the rare crossings?", tuple(figures)) if figures else None


def figure_groups(ctx: FigureContext) -> list[FigureGroup]:
    """Every figure group of the report, in reading order (groups without figures left out):
    a sweep's trend first, the per-scenario figures (maps, orientation curves, box plots, speed
    curves, probability plots) of the ``chosen`` scenarios only, and for a sweep the swept-key
    figures of the chosen scenarios' other keys and of the FDAF only
    (:func:`campaign.report.trend_figures.sweep_quantities`)."""
    per = ctx if ctx.chosen is None else chosen_context(ctx)
    groups = [trend_group(ctx), deck_group(per), planes_group(per), amplification_group(per),
              swept_group(ctx), random_group(ctx), extremes_group(per)]
    return [g for g in groups if g is not None and g.figures]
