"""Monte Carlo campaigns of vehicle-bridge interaction (VBI) on short-span solid slab bridges."""

__version__ = "0.1.0"
