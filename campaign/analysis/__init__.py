"""Stage 6, the analysis: dynamic amplification (DAF, FDAF) of the stored envelopes, statistics
over seeds, critical orientations, design moments, extreme-value fits, and the ``stats/`` tables
of a store.

:mod:`~campaign.analysis.amplification` (on arrays), :mod:`~campaign.analysis.cube` (rows as
arrays, scenarios), :mod:`~campaign.analysis.reading` (the one reader of data files),
:mod:`~campaign.analysis.factors` (per-crossing tables), :mod:`~campaign.analysis.critical`,
:mod:`~campaign.analysis.statistics`, :mod:`~campaign.analysis.extremes`,
:mod:`~campaign.analysis.design`, :mod:`~campaign.analysis.scenario` (one scenario, streamed),
:mod:`~campaign.analysis.sink` (tables written a part at a time),
:mod:`~campaign.analysis.tables` (compute, save, load), :mod:`~campaign.analysis.precision`
(confidence of the mean FDAF per scenario).
"""

from importlib import import_module

# imported now: the function shares its name with its module, which importing a submodule
# binds on the package (numpy only)
from campaign.analysis.amplification import Amplification, amplification

_HOMES = {
    "critical": ("critical_orientations",),
    "design": ("design_moments", "design_planes", "wood_armer_bound"),
    "extremes": ("extreme_value_table", "sample_extremes"),
    "factors": ("job_factors", "node_daf"),
    "statistics": ("bootstrap_mean_ci", "grouped_statistics", "seed_statistics"),
    "tables": ("StatsTables", "compute_stats", "load_stats", "stats_current"),
}
"""Module of each name the package offers (imported on first use: a process that needs one
module, e.g. a worker drawing a figure, does not import scipy.stats for the others)."""
_HOME = {name: module for module, names in _HOMES.items() for name in names}
__all__ = [
    "Amplification",
    "StatsTables",
    "amplification",
    "bootstrap_mean_ci",
    "compute_stats",
    "critical_orientations",
    "design_moments",
    "design_planes",
    "extreme_value_table",
    "grouped_statistics",
    "job_factors",
    "load_stats",
    "node_daf",
    "sample_extremes",
    "seed_statistics",
    "stats_current",
    "wood_armer_bound",
]


def __getattr__(name: str):  # noqa: ANN202 - any of the names above
    """One of the package's names, from its module."""
    if name in _HOME:
        return getattr(import_module(f"campaign.analysis.{_HOME[name]}"), name)
    raise AttributeError(f"module 'campaign.analysis' has no attribute {name!r}")
