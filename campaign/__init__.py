"""Monte Carlo campaigns of vehicle-bridge interaction (VBI) on short-span solid slab bridges.

The Python API: :func:`launch` runs a campaign config into its store, :func:`open_store` reads
a store for pandas.
"""

__version__ = "0.1.0"

from campaign.api import launch, open_store  # noqa: E402

__all__ = ["launch", "open_store", "__version__"]
