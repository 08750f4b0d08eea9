"""Stage 5, the store: a directory of Parquet datasets and a job table, written atomically by
one writer at a time (:mod:`~campaign.store.lock`), read by pandas, DuckDB, polars, pyarrow and
xarray (:mod:`~campaign.store.xarray`). Every data file's size and hash are recorded
(:mod:`~campaign.store.checksums`); :mod:`~campaign.store.verify` checks a store,
:mod:`~campaign.store.repair` heals it, :mod:`~campaign.store.compact` merges its files, and
:mod:`~campaign.store.reading` reads either layout. It knows nothing of physics."""

from campaign.store.store import Store, open_store

__all__ = ["Store", "open_store"]
