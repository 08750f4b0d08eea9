"""Characteristic values from extreme-value fits of the per-crossing FDAF of a scenario.

Per scenario and moment type (plane types over all orientations), the Gumbel and the
generalised extreme-value (GEV) distribution of :mod:`scipy.stats` (``gumbel_r``,
``genextreme``; GEV shape ``c`` in scipy's sign, c > 0 bounded above) are fitted to the FDAF of
the crossings by the method of L-moments: the unbiased probability-weighted moments b0, b1, b2
(Landwehr, Matalas & Wallis 1979, Water Resour. Res. 15(5)), lambda1 = b0, lambda2 = 2 b1 - b0,
tau3 = (6 b2 - 6 b1 + b0) / lambda2 (Hosking 1990, J. R. Statist. Soc. B 52(1), eqs 2.1-2.3);
Gumbel scale = lambda2 / ln 2, location = lambda1 - Euler's gamma x scale; GEV shape from
Hosking, Wallis & Wood (1985, Technometrics 27(3), eq. 14): z = 2 / (3 + tau3) - ln 2 / ln 3,
c = 7.8590 z + 2.9554 z^2 (error below 9e-4 for -0.5 < c < 0.5), then scale
= lambda2 c / ((1 - 2^-c) Gamma(1 + c)) and location = lambda1 - scale (1 - Gamma(1 + c)) / c.
L-moment estimates are closed forms, so the ``N_BOOT`` bootstrap refits are one vectorised step
(scipy's maximum-likelihood ``fit`` takes about a second per GEV fit here), and they are as
efficient as maximum likelihood for samples of a few hundred (Hosking et al. 1985).

Goodness of fit: the Anderson-Darling statistic A^2 (Anderson & Darling 1954, Ann. Math. Statist.
23(2)) and the Kolmogorov-Smirnov distance D of the sample against the fitted distribution (A^2
is infinite when a crossing lies outside a fitted GEV's support). Fitted and empirical 95th and
99th percentiles each get a bootstrap percentile 95 % interval, on the resamples of the mean's
interval in the summary (:func:`campaign.analysis.statistics.boot_counts`, seeded by
(seed, n)); the empirical percentile is numpy's linear one, as the summary's ``p95``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from campaign.analysis.statistics import BOOT_SEED, LEVEL, N_BOOT, boot_counts
from campaign.columns import MOMENTS, PLANE_MOMENTS

PROBABILITIES = (0.95, 0.99)
"""Non-exceedance probabilities of the characteristic values."""
METHODS = ("empirical", "gumbel", "gev")
MIN_SAMPLE = 5
"""Fewest finite FDAF values for a fit."""
EV_MOMENTS = (*MOMENTS, *PLANE_MOMENTS)
"""Moment types fitted (plane types: the FDAF over all orientations)."""


def _pwm_weights(n: int) -> np.ndarray:
    """(n, 3) weights of the unbiased b0, b1, b2 on the order statistics (rank j + 1)."""
    j = np.arange(n, dtype=float)
    w1 = j / (n - 1)
    return np.stack([np.ones(n), w1, w1 * (j - 1) / (n - 2)], axis=1) / n


def _from_pwm(b0: np.ndarray, b1: np.ndarray, b2: np.ndarray) -> tuple[np.ndarray, ...]:
    """lambda1, lambda2, tau3 from probability-weighted moments."""
    l2 = 2.0 * b1 - b0
    with np.errstate(divide="ignore", invalid="ignore"):
        t3 = (6.0 * b2 - 6.0 * b1 + b0) / l2
    return b0, l2, t3


def lmoments(sorted_sample: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sample L-moments lambda1, lambda2 and the L-skewness tau3 along the last axis.

    Parameters
    ----------
    sorted_sample : ndarray (..., n)
        Samples sorted in increasing order along the last axis, n >= 3.
    """
    b = sorted_sample @ _pwm_weights(sorted_sample.shape[-1])
    return _from_pwm(*np.moveaxis(b, -1, 0))


def gumbel_params(l1: np.ndarray, l2: np.ndarray) -> dict[str, np.ndarray]:
    """Gumbel location and scale from lambda1, lambda2 (``shape`` NaN)."""
    scale = l2 / np.log(2.0)
    return {"shape": np.full(np.shape(l1), np.nan), "loc": l1 - np.euler_gamma * scale,
            "scale": scale}


def gev_params(l1: np.ndarray, l2: np.ndarray, t3: np.ndarray) -> dict[str, np.ndarray]:
    """GEV shape (scipy's c), location and scale from lambda1, lambda2, tau3."""
    z = 2.0 / (3.0 + t3) - np.log(2.0) / np.log(3.0)
    c = 7.8590 * z + 2.9554 * z * z
    small = np.abs(c) < 1e-9  # the Gumbel limit
    cc = np.where(small, 1.0, c)
    from scipy import special  # here: a process that only reads these tables needs no scipy

    g = special.gamma(1.0 + cc)
    with np.errstate(invalid="ignore", over="ignore"):
        scale = np.where(small, l2 / np.log(2.0), l2 * cc / (-np.expm1(-cc * np.log(2.0)) * g))
        loc = np.where(small, l1 - np.euler_gamma * scale,
                       l1 - scale * -np.expm1(special.gammaln(1.0 + cc)) / cc)
    return {"shape": c, "loc": loc, "scale": scale}


def _fit(method: str, lmom: tuple[np.ndarray, np.ndarray, np.ndarray]) -> dict[str, np.ndarray]:
    """Parameters of ``method`` ('gumbel' or 'gev') from L-moments (lambda1, lambda2, tau3)."""
    l1, l2, t3 = lmom
    return gumbel_params(l1, l2) if method == "gumbel" else gev_params(l1, l2, t3)


def _dist(method: str, p: dict) -> tuple[Any, tuple, dict]:
    """The scipy distribution of ``method`` (an ``rv_continuous``), its shape arguments and
    location/scale. scipy.stats is imported here, when a fit is drawn or made: the report's
    own process reads the fitted tables without it (about 1 s of imports on this machine)."""
    from scipy import stats

    where = {"loc": p["loc"], "scale": p["scale"]}
    if method == "gumbel":
        return stats.gumbel_r, (), where
    return stats.genextreme, (p["shape"],), where


def fitted_ppf(method: str, p: dict, probs: np.ndarray) -> np.ndarray:
    """Quantiles of fitted distributions (parameter arrays broadcast against ``probs``)."""
    dist, shape, where = _dist(method, p)
    return dist.ppf(probs, *shape, **where)


def goodness_of_fit(sorted_sample: np.ndarray, method: str, p: dict) -> tuple[float, float]:
    """Anderson-Darling A^2 and Kolmogorov-Smirnov D of a sorted 1-D sample against the fitted
    distribution of ``method`` with parameters ``p``."""
    dist, shape, where = _dist(method, p)
    n = sorted_sample.size
    i = np.arange(1, n + 1)
    with np.errstate(divide="ignore"):
        log_cdf = dist.logcdf(sorted_sample, *shape, **where)
        log_sf = dist.logsf(sorted_sample, *shape, **where)
    terms = (2 * i - 1) * (log_cdf + log_sf[::-1])
    cdf = np.exp(log_cdf)
    d = max(np.max(i / n - cdf), np.max(cdf - (i - 1) / n))
    return float(-n - terms.sum() / n), float(d)


def _interval(values: np.ndarray, level: float) -> np.ndarray:
    """Percentile interval (2, ...) of bootstrap values along axis 0, NaNs left out."""
    tails = [(1.0 - level) / 2.0, (1.0 + level) / 2.0]
    with np.errstate(invalid="ignore"):
        return np.nanquantile(values, tails, axis=0)


RESAMPLE_VALUES = 1 << 18
"""Values of the resamples formed at a time by :func:`resamples` (2 MB of indices)."""


def resamples(sample: np.ndarray, n_boot: int, seed: int) -> np.ndarray:
    """(n_boot, n) bootstrap resamples of ``sample`` (given in crossing order), each sorted:
    the resamples of the summary's interval of the mean (:func:`boot_counts`)."""
    n = sample.size
    order = np.argsort(sample, kind="stable")
    counts, ordered = boot_counts(n, n_boot, seed), sample[order]
    out = np.empty((n_boot, n))
    rows = max(1, RESAMPLE_VALUES // max(1, n))  # a few rows at a time: small temporaries
    positions = np.arange(n)
    for start in range(0, n_boot, rows):
        block = counts[start : start + rows, order]
        idx = np.repeat(np.tile(positions, len(block)), block.ravel())
        out[start : start + len(block)] = ordered[idx].reshape(len(block), n)
    return out


def sample_extremes(
    sample: np.ndarray, n_boot: int = N_BOOT, seed: int = BOOT_SEED, level: float = LEVEL
) -> list[dict[str, float]]:
    """Empirical, Gumbel and GEV characteristic values of one sample (one dict per method).

    Returns
    -------
    list of dict
        ``method``, ``n``, ``shape``, ``loc``, ``scale``, ``ad``, ``ks`` and for each p of
        ``PROBABILITIES`` ``p95`` (the value, -), ``p95_low``, ``p95_high`` (bootstrap interval);
        NaN where there are fewer than ``MIN_SAMPLE`` values.
    """
    raw = np.asarray(sample, float)
    raw = raw[np.isfinite(raw)]  # in crossing order: the resamples index it
    x = np.sort(raw)
    names = [f"p{round(100 * p)}" for p in PROBABILITIES]
    rows = [{"method": m, "n": x.size} for m in METHODS]
    if x.size < MIN_SAMPLE or np.ptp(x) == 0.0:
        return [{**r, **dict.fromkeys(("shape", "loc", "scale", "ad", "ks"), np.nan),
                 **{f"{k}{s}": np.nan for k in names for s in ("", "_low", "_high")}}
                for r in rows]
    boot = resamples(raw, n_boot, seed)
    probs = np.asarray(PROBABILITIES)
    lmom, boot_lmom = lmoments(x), lmoments(boot)
    for row in rows:
        m = row["method"]
        if m == "empirical":
            value = np.percentile(x, 100 * probs)
            draws = np.percentile(boot, 100 * probs, axis=1).T
            row.update(shape=np.nan, loc=np.nan, scale=np.nan, ad=np.nan, ks=np.nan)
        else:
            point = _fit(m, lmom)
            value = fitted_ppf(m, point, probs)
            with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
                fits = {k: v[:, None] for k, v in _fit(m, boot_lmom).items()}
                draws = fitted_ppf(m, fits, probs[None, :])
            ad, ks = goodness_of_fit(x, m, point)
            row.update({k: float(v) for k, v in point.items()}, ad=ad, ks=ks)
        ci = _interval(draws, level)
        for k, name in enumerate(names):
            row.update({name: float(value[k]), f"{name}_low": float(ci[0, k]),
                        f"{name}_high": float(ci[1, k])})
    return rows


def extreme_value_table(
    factors: pd.DataFrame, by: list[str], n_boot: int = N_BOOT, seed: int = BOOT_SEED
) -> pd.DataFrame:
    """Extreme-value characteristic values of the FDAF per group and moment type.

    Parameters
    ----------
    factors : DataFrame
        Per-crossing factor rows (:func:`campaign.analysis.factors.job_factors`).
    by : list of str
        Scenario key columns.

    Returns
    -------
    DataFrame
        ``by``, ``moment``, ``quantity`` ('fdaf') and the columns of :func:`sample_extremes`,
        one row per method.
    """
    f = factors[factors["theta"].isna() & factors["moment"].isin(EV_MOMENTS)]
    rows = []
    for key, g in f.groupby([*by, "moment"], dropna=False, sort=True, observed=True):
        keys = dict(zip([*by, "moment"], key, strict=True))
        rows += [{**keys, "quantity": "fdaf", **r}
                 for r in sample_extremes(g["fdaf"].to_numpy(float), n_boot, seed)]
    return pd.DataFrame(rows)
