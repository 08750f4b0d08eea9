"""Stage 1, the config: YAML -> validated frozen models -> canonical form and hash.

:mod:`~campaign.config.schema` (the campaign model), :mod:`~campaign.config.blocks` (the
physical blocks), :mod:`~campaign.config.sweeps` (dotted grid and random keys),
:mod:`~campaign.config.distributions` (the random block's forms),
:mod:`~campaign.config.variants` (parameters of a grid cell, checks across blocks on every cell),
:mod:`~campaign.config.loading` (YAML), :mod:`~campaign.config.messages` (one-line errors),
:mod:`~campaign.config.checks` (physical combinations), :mod:`~campaign.config.canonical`
(canonical JSON and hashes). The config knows nothing of jobs, stores or backends;
:mod:`campaign.run.plan` expands it once into a plan.
"""

from importlib import import_module

_HOMES = {
    "canonical": ("canonical_config", "canonical_json", "config_hash", "normalise"),
    "loading": ("load_config", "parse_config", "validate_config"),
    "schema": ("CampaignConfig",),
}
"""Module of each name the package offers (imported on first use: the command line checks a
count without importing the models)."""
_HOME = {name: module for module, names in _HOMES.items() for name in names}
__all__ = [
    "CampaignConfig",
    "ConfigError",
    "canonical_config",
    "canonical_json",
    "config_hash",
    "load_config",
    "normalise",
    "parse_config",
    "validate_config",
]


def __getattr__(name: str):  # noqa: ANN202 - any of the names above
    """One of the package's names, from its module."""
    if name == "ConfigError":
        from campaign.errors import ConfigError

        return ConfigError
    if name in _HOME:
        return getattr(import_module(f"campaign.config.{_HOME[name]}"), name)
    raise AttributeError(f"module 'campaign.config' has no attribute {name!r}")
