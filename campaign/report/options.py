"""The report's options that the command line needs before the report's code is imported
(their defaults and their checks): this module imports nothing else, so ``campaign --help``
and a bad option answer at once."""

from campaign.errors import ReportError

CODE_FACTOR = 1.26
"""Default code dynamic factor the FDAF is compared with (the study's deck)."""
SMALL_SHARE = 0.10
"""A moment is small when its static magnitude is below this share of its family's governing
moment. Why 10 %: the nodal moment recovery of the 0.5 m mesh leaves a one-element hogging
m_x of about -1.84 kN m/m at the supports, 2-3 % of the governing sagging m_x; 10 % keeps
every such artefact out with a margin of three. Below it, a dynamic increment of a few per cent
of the governing moment (the deck's overall vibration, which does not scale with the small
moment) already moves the ratio by tens of per cent, so the ratio measures that vibration over
a small denominator rather than an amplification of the moment."""


def check_options(code_factor: float, design_quantile: float | None, small_share: float) -> None:
    """One-line :class:`~campaign.errors.ReportError` for an option out of range."""
    if not code_factor > 0:
        raise ReportError(f"code factor: must be > 0 (got {code_factor})")
    if design_quantile is not None and not 0.0 < design_quantile <= 1.0:
        raise ReportError(f"design quantile: must be in (0, 1] (got {design_quantile})")
    if not 0.0 < small_share < 1.0:
        raise ReportError(f"small share: must be in (0, 1) (got {small_share})")
