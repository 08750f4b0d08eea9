"""Monte Carlo campaigns of vehicle-bridge interaction (VBI) on short-span solid slab bridges.

The pipeline, one package per stage: :mod:`campaign.config` -> :mod:`campaign.run` (plan, jobs,
backends) -> :mod:`campaign.engine` (on :mod:`campaign.physics`) -> :mod:`campaign.store` ->
:mod:`campaign.analysis` -> :mod:`campaign.report`. The Python API: :func:`launch` runs a campaign
config into its store, :func:`open_store` reads a store.
"""

import logging

from campaign.allocator import set_allocator_defaults
from campaign.version import __version__

set_allocator_defaults()  # before anything imports pyarrow

logging.getLogger(__name__).addHandler(logging.NullHandler())

__all__ = ["__version__", "launch", "load_stats", "open_store"]


def __getattr__(name: str):  # noqa: ANN202 - the API's functions, imported when first asked for
    """``campaign.launch`` and the rest of :mod:`campaign.api`, imported on first use: a worker
    process that unpickles one function of a stage imports that stage only (importing the whole
    API costs about a second more on two cores). This is the package's one lazy import."""
    if name in __all__:
        from campaign import api

        return getattr(api, name)
    raise AttributeError(f"module 'campaign' has no attribute {name!r}")
