"""The assessment's array maths: capacities on every plane, design actions, rating factors,
per-crossing margins and the probability that a crossing exceeds the capacity.

Moments are per unit breadth (kN m/m) in the sense of a face: sagging for ``bottom`` and the
hogging magnitude (minus the signed moment) for ``top``. On the plane of normal at theta to x,
orthogonal reinforcement gives the capacity m_n* = m_x* cos^2 theta + m_y* sin^2 theta (the
study's equation (10) with m_xy = 0). With the design permanent moment
E_G = gamma_G m_G (each permanent group with its own factor, the ``*_inf`` factor where it
relieves the face) and the traffic moment m_Q,

    E_d = E_G + gamma_Q m_Q,        RF = (m_n* - E_G) / (gamma_Q m_Q),

undefined (NaN) where the traffic does not load the face on that plane (m_Q <= 0). A crossing's
margin is the same ratio with unfactored actions, (m_n* - m_G) / m_Q, its own total moments as
m_Q; it exceeds the capacity when its margin is below 1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from campaign.analysis.extreme_values import (
    LEVEL,
    MIN_SAMPLE,
    N_BOOT,
    _fit,
    _interval,
    lmoments,
    resamples,
)

FACES = ("bottom", "top")
"""Faces: sagging against the bottom layers, hogging against the top layers."""
FACE_SIGN = {"bottom": 1.0, "top": -1.0}
"""Sign turning a signed moment (sagging positive) into the face's sense."""
RF_ACTIONS = ("rf_code", "rf_campaign", "rf_total")
"""The rating factors of the three traffic actions: the code's allowance, the campaign's FDAF,
the characteristic total moment."""


@dataclass(frozen=True)
class Factors:
    """Load factors (-): permanent (self-weight and edge loads), surfacing and traffic, with
    the factors of a permanent group that relieves the face.

    Attributes
    ----------
    name : str
        The set's name ('explicit' for given values).
    dead, surfacing, traffic : float
    dead_inf, surfacing_inf : float
    source : str
        Code and table the set comes from.
    """

    name: str
    dead: float
    surfacing: float
    traffic: float
    dead_inf: float = 1.0
    surfacing_inf: float = 1.0
    source: str = ""


FACTOR_SETS = {
    "en1990_str": Factors("en1990_str", 1.35, 1.35, 1.35, 1.0, 1.0,
                          "EN 1990:2002+A1:2005 Annex A2, Table A2.4(B), set B (STR): "
                          "gamma_G,sup 1.35, gamma_G,inf 1.00, gamma_Q 1.35 (road traffic)"),
    "aashto_lrfr_inventory": Factors("aashto_lrfr_inventory", 1.25, 1.50, 1.75, 0.90, 0.65,
                                     "AASHTO MBE (3rd ed., 2018) Table 6A.4.2.2-1, Strength I "
                                     "inventory: DC 1.25, DW 1.50, LL 1.75; minima of LRFD "
                                     "Table 3.4.1-2: DC 0.90, DW 0.65"),
    "aashto_lrfr_operating": Factors("aashto_lrfr_operating", 1.25, 1.50, 1.35, 0.90, 0.65,
                                     "AASHTO MBE (3rd ed., 2018) Table 6A.4.2.2-1, Strength I "
                                     "operating: DC 1.25, DW 1.50, LL 1.35; minima of LRFD "
                                     "Table 3.4.1-2: DC 0.90, DW 0.65"),
}
"""The named load-factor sets of the ``assessment.factors`` key."""


def factor_set(value: str | dict | object) -> Factors:
    """The :class:`Factors` of a config value: a set's name, or explicit factors (a mapping
    or model with ``dead``, ``surfacing``, ``traffic`` and optional ``*_inf``)."""
    if isinstance(value, str):
        return FACTOR_SETS[value]
    given = value if isinstance(value, dict) else value.model_dump()  # type: ignore[union-attr]
    return Factors("explicit", **given, source="given in the config")


def plane_capacity(cx: float | np.ndarray, cy: float | np.ndarray,
                   theta_deg: np.ndarray) -> np.ndarray:
    """m_n* = m_x* cos^2 theta + m_y* sin^2 theta (kN m/m) on the planes ``theta_deg``
    (broadcast against the capacities)."""
    t = np.radians(np.asarray(theta_deg, float))
    return cx * np.cos(t) ** 2 + cy * np.sin(t) ** 2


def design_permanent(dead: np.ndarray, surfacing: np.ndarray, f: Factors) -> np.ndarray:
    """E_G = gamma_G m_G summed over the two permanent groups (moments in the face's sense):
    the sup factor where a group loads the face, the inf factor where it relieves it."""
    g_dead = np.where(dead > 0, f.dead, f.dead_inf)
    g_surf = np.where(surfacing > 0, f.surfacing, f.surfacing_inf)
    return g_dead * dead + g_surf * surfacing


def rating_factor(capacity: np.ndarray, permanent_design: np.ndarray,
                  traffic_design: np.ndarray) -> np.ndarray:
    """RF = (m_n* - E_G) / (gamma_Q m_Q); NaN where gamma_Q m_Q <= 0 (the face is not loaded)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(traffic_design > 0, (capacity - permanent_design) / traffic_design,
                        np.nan)


def margins(capacity: np.ndarray, permanent: np.ndarray | float, traffic: np.ndarray,
            out: np.ndarray | None = None) -> np.ndarray:
    """Unfactored margins (m_n* - m_G) / m_Q; +inf where m_Q <= 0 (never governs).

    ``out`` (float64, of the broadcast shape): written and returned, so that a caller that
    forms many margins reuses one buffer.
    """
    if out is None:
        out = np.empty(np.broadcast_shapes(np.shape(capacity), np.shape(permanent),
                                           np.shape(traffic)))
    loaded = traffic > 0
    np.subtract(capacity, permanent, out=out)
    np.divide(out, traffic, out=out, where=loaded)
    out[~loaded] = np.inf
    return out


def upper_quantile_keep(n: int, q: float) -> int:
    """How many of the largest of ``n`` values numpy's linear ``quantile(q)`` needs: the
    order statistics floor((n - 1) q) and the one above it."""
    return n - int(np.floor((n - 1) * q))


INSERTION_KEEP = 16
"""Up to this many kept values, :func:`fold_largest` inserts row by row (2 ``keep`` elementwise
passes a row, contiguous, beside a copy of ``keep`` rows only); beyond it, it partitions the
block with the kept rows (whose cost does not grow with ``keep``)."""


def fold_largest(kept: np.ndarray | None, rows: np.ndarray, keep: int, sign: float = 1.0,
                 dtype: np.dtype | type | None = None) -> np.ndarray:
    """The ``keep`` largest values of every column of ``kept`` and ``sign`` x ``rows``
    together (in ``dtype``), without a copy of the whole block of rows.

    Parameters
    ----------
    kept : ndarray (K, ...) or None
        What an earlier call returned (None: nothing yet).
    rows : ndarray (J, ...)
        Further values (finite), one row per crossing.
    keep : int
        How many to keep, >= 1.
    sign : float
        +1 or -1: the values are ``rows`` or their negatives.
    dtype : dtype, optional
        The kept values' type (default: ``kept``'s, else ``rows``'); rows are cast, then
        negated, one at a time.

    Returns
    -------
    ndarray (min(K + J, keep), ...)
        The largest values of each column, in no particular order along axis 0. Once
        ``kept`` holds ``keep <= INSERTION_KEEP`` rows of ``dtype`` it is updated in place and
        returned (a reduction's running values keep their place in memory).
    """
    dtype = np.dtype(dtype or (kept.dtype if kept is not None else rows.dtype))
    if keep > INSERTION_KEEP:
        both = _signed(rows, dtype, sign) if kept is None else \
            np.concatenate([kept, _signed(rows, dtype, sign)])
        if len(both) <= keep:
            return both
        # a copy: a slice would keep the whole block alive
        return np.partition(both, len(both) - keep, axis=0)[-keep:].copy()
    have = 0 if kept is None else len(kept)
    if have < keep:  # the first rows fill the kept ones; only they are copied at once
        head = _signed(rows[: keep - have], dtype, sign)
        kept = head if kept is None else np.concatenate([kept, head])
        rows = rows[keep - have:]
        if not len(rows):
            return kept
    out = kept if kept.dtype == dtype and kept.flags.writeable else kept.astype(dtype)
    carry, high = np.empty_like(out[0]), np.empty_like(out[0])
    for row in rows:  # each pass keeps the larger and carries the smaller: the least falls out
        carry[...] = row
        if sign < 0:
            np.negative(carry, out=carry)
        for k in range(keep):
            np.maximum(out[k], carry, out=high)
            np.minimum(out[k], carry, out=carry)
            out[k] = high
    return out


def _signed(rows: np.ndarray, dtype: np.dtype, sign: float) -> np.ndarray:
    """``sign`` x ``rows`` as a new array of ``dtype``."""
    block = rows.astype(dtype)
    if sign < 0:
        np.negative(block, out=block)
    return block


def beta_index(p: np.ndarray | float) -> np.ndarray:
    """Reliability index beta = -Phi^-1(p)."""
    from scipy.special import ndtri  # scipy.special only: the report avoids scipy.stats

    return -ndtri(np.asarray(p, float))


def fitted_sf(method: str, params: dict[str, np.ndarray], x: float) -> np.ndarray:
    """P(X > x) of the Gumbel or GEV (scipy's shape sign c: c > 0 bounded above) fitted by
    :mod:`campaign.analysis.extreme_values`, in closed form: 1 - exp(-t) with t = exp(-z) (Gumbel)
    or t = (1 - c z)^(1/c) where 1 - c z > 0 (GEV), z = (x - loc) / scale; beyond the GEV's
    support the probability is 0 (above its bound) or 1 (below it)."""
    z = (x - np.asarray(params["loc"], float)) / np.asarray(params["scale"], float)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        if method == "gumbel":
            return -np.expm1(-np.exp(-z))
        c = np.asarray(params["shape"], float)
        base = 1.0 - c * z
        tiny = np.abs(c) < 1e-9
        t = np.where(tiny, np.exp(-z), np.where(base > 0, base ** (1.0 / np.where(tiny, 1.0, c)),
                                                 0.0))
        inside = tiny | (base > 0)
        return np.where(inside, -np.expm1(-t), np.where(c > 0, 0.0, 1.0))


def over_crossings(p: np.ndarray | float, n: float) -> np.ndarray:
    """Probability of at least one exceedance in ``n`` independent crossings, 1 - (1 - p)^n."""
    return -np.expm1(n * np.log1p(-np.asarray(p, float)))


def exceedance(sample: np.ndarray, crossings: float, method: str = "gev",
               n_boot: int = N_BOOT, seed: int = 0, level: float = LEVEL) -> dict[str, float]:
    """Probability that a crossing's margin is below 1, from an extreme-value fit.

    The margins are minima over the deck, so ``-margin`` is fitted by the L-moment Gumbel or
    GEV of :mod:`campaign.analysis.extreme_values` (the fits of the FDAF), p = P(-margin > -1); the
    interval is the bootstrap percentile interval of the refits on the resamples of those fits.

    Parameters
    ----------
    sample : ndarray
        Margins of the crossings (non-finite values left out).
    crossings : float
        The number of crossings ``p_n`` is stated over.
    method : {'gev', 'gumbel'}

    Returns
    -------
    dict
        ``method``, ``n``, ``p``, ``p_low``, ``p_high`` (one crossing), ``p_n``, ``p_n_low``,
        ``p_n_high`` (``crossings`` crossings), ``beta`` (of ``p``), ``beta_n`` (of ``p_n``),
        ``empirical`` (the fraction of the sample below 1), ``margin_bound`` (the smallest
        margin a GEV bounded above allows, else NaN); NaN with fewer than ``MIN_SAMPLE``
        finite margins.
    """
    raw = np.asarray(sample, float)
    raw = -raw[np.isfinite(raw)]
    out: dict[str, float] = {"method": method, "n": raw.size}  # type: ignore[dict-item]
    keys = ("p", "p_low", "p_high", "p_n", "p_n_low", "p_n_high", "beta", "beta_n")
    if raw.size < MIN_SAMPLE or np.ptp(raw) == 0.0:
        return {**out, **dict.fromkeys(keys, np.nan), "empirical": np.nan,
                "margin_bound": np.nan}

    def sf(lmom: tuple) -> np.ndarray:
        return fitted_sf(method, _fit(method, lmom), -1.0)

    point = lmoments(np.sort(raw))
    fit = _fit(method, point)
    c = float(fit["shape"])
    # a GEV with c > 0 is bounded above: -margin <= loc + scale / c, no margin below the bound
    out["margin_bound"] = float(-(fit["loc"] + fit["scale"] / c)) if method == "gev" and c > 0 \
        else np.nan
    p = float(sf(point))
    low, high = _interval(sf(lmoments(resamples(raw, n_boot, seed))), level)
    out.update(p=p, p_low=float(low), p_high=float(high))
    for name, v in (("p_n", p), ("p_n_low", low), ("p_n_high", high)):
        out[name] = float(over_crossings(v, crossings))
    out.update(beta=float(beta_index(p)), beta_n=float(beta_index(out["p_n"])),
               empirical=float(np.mean(raw > -1.0)))
    return out
