"""Stage 7, the report: the small-number rule (:mod:`~campaign.report.small`), the summary table
(:mod:`~campaign.report.tables`), the findings (:mod:`~campaign.report.findings`), the methods
text (:mod:`~campaign.report.methods`), figures (:mod:`~campaign.report.figures`) grouped with
their captions (:mod:`~campaign.report.groups`), and the self-contained HTML
(:mod:`~campaign.report.sections`, :mod:`~campaign.report.page`, :mod:`~campaign.report.html`);
:mod:`~campaign.report.options` holds the settings the command line needs first."""

from importlib import import_module

_HOMES = {
    "findings": ("findings_table",),
    "html": ("run_report",),
    "options": ("CODE_FACTOR", "SMALL_SHARE"),
    "small": ("static_shares",),
    "tables": ("format_summary", "summary_table"),
}
"""Module of each name the package offers (imported on first use: the command line reads the
options' defaults without importing the report's code)."""
_HOME = {name: module for module, names in _HOMES.items() for name in names}
__all__ = ["CODE_FACTOR", "SMALL_SHARE", "findings_table", "format_summary", "run_report",
           "static_shares", "summary_table"]


def __getattr__(name: str):  # noqa: ANN202 - any of the names above
    """One of the package's names, from its module."""
    if name in _HOME:
        return getattr(import_module(f"campaign.report.{_HOME[name]}"), name)
    raise AttributeError(f"module 'campaign.report' has no attribute {name!r}")
