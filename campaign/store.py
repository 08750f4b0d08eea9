"""The campaign store: a directory of Parquet datasets and a job table, written atomically.

Layout under the store directory::

    campaign.json                 canonical config, its hash, target seeds, planned jobs
    envelopes/kind=<kind>/<job_id>.parquet   one row per node per job
    planes/kind=<kind>/<job_id>.parquet      one row per node per plane orientation per job
    jobs/<job_id>.json            the job table: one record per finished (done or failed) job
    .tmp/                         files being written (renamed into place when whole)

``kind`` ('static' or 'total') is the Hive partition key. Every file also holds the columns
``path`` (text), ``speed`` (m/s; 0.0 for static), ``seed`` (index; -1 for static), ``job_id``,
``road_class`` (null for static) and ``damping_ratio``, so a query on them needs no join:
``pandas.read_parquet("<store>/envelopes", filters=[("path", "==", "1")])``. (Hive directories
by path and speed would be read back as int32 / text columns by pyarrow's type inference, and
then a filter such as ``("path", "==", "1")`` fails; keeping them in the files keeps their types.)

A job's data files are written first, each to ``.tmp`` and renamed into place, and its job
record last: a job is finished exactly when its record exists. One file per job and table, named
by the job id, so a rerun replaces and never duplicates. The store knows nothing of physics.
"""

from __future__ import annotations

import json
import os
import shutil
import uuid
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from campaign.config import CampaignError

FORMAT = 1
TABLES = ("envelopes", "planes")
META = "campaign.json"
SCENARIO_KEYS = ["kind", "path", "speed", "road_class", "damping_ratio"]

_KEYS = [
    ("path", pa.string()),
    ("speed", pa.float64()),
    ("seed", pa.int64()),
    ("job_id", pa.string()),
    ("road_class", pa.string()),
    ("damping_ratio", pa.float64()),
]
_MOMENTS = ["mx_max", "mx_min", "my_max", "my_min", "mxy_max", "mxy_min"]
_PLANES = ["mn_max", "mn_min", "mnt_max", "mnt_min"]
_VALUES = set(_MOMENTS + _PLANES)
SCHEMAS = {
    "envelopes": pa.schema(
        _KEYS + [("x", pa.float64()), ("y", pa.float64())] + [(c, pa.float64()) for c in _MOMENTS]
    ),
    "planes": pa.schema(
        _KEYS
        + [("x", pa.float64()), ("y", pa.float64()), ("theta", pa.int16())]
        + [(c, pa.float64()) for c in _PLANES]
    ),
}
"""Columns of each table's files (``kind`` comes from the partition directory)."""


class StoreError(CampaignError):
    """A store that cannot be used as asked (another campaign's, not a store, missing)."""


class Store:
    """A campaign store directory: atomic writes for the launcher, pandas reads for users.

    Parameters
    ----------
    root : path
        The store directory.
    """

    def __init__(self, root: str | os.PathLike[str]):
        self.root = Path(root)
        self.jobs_dir = self.root / "jobs"
        self.tmp_dir = self.root / ".tmp"

    def __repr__(self) -> str:
        return f"Store({str(self.root)!r})"

    # --- metadata --------------------------------------------------------------------------

    @property
    def meta_path(self) -> Path:
        """The ``campaign.json`` file."""
        return self.root / META

    def exists(self) -> bool:
        """True when the directory holds a campaign store."""
        return self.meta_path.is_file()

    def meta(self) -> dict[str, Any]:
        """Contents of ``campaign.json``."""
        if not self.exists():
            raise StoreError(f"{self.root}: not a campaign store (no {META})")
        return json.loads(self.meta_path.read_text(encoding="utf-8"))

    def prepare(self, meta: dict[str, Any], *, new_store: bool = False) -> None:
        """Make the directory a store for the campaign described by ``meta``.

        An existing store of the same config hash is kept (its metadata updated); one of another
        hash is refused unless ``new_store``, which deletes it first. A non-empty directory that
        is not a store is always refused.

        Raises
        ------
        StoreError
        """
        if self.root.exists() and not self.root.is_dir():
            raise StoreError(f"{self.root} is a file, not a store directory")
        if self.exists():
            old = self.meta()
            if old.get("config_hash") != meta["config_hash"]:
                if not new_store:
                    raise StoreError(
                        f"{self.root} holds another campaign ('{old.get('name')}', config hash "
                        f"{old.get('config_hash')}, not {meta['config_hash']}); use --new-store "
                        "(new_store=True) to replace it or --store to choose another directory"
                    )
                shutil.rmtree(self.root)
            else:
                meta = {**meta, "created": old.get("created", meta.get("created"))}
        elif self.root.exists() and any(p.name != self.tmp_dir.name for p in self.root.iterdir()):
            raise StoreError(
                f"{self.root} exists and is not a campaign store; choose another --store"
            )
        for d in (self.root, self.jobs_dir, self.tmp_dir, *(self.root / t for t in TABLES)):
            d.mkdir(parents=True, exist_ok=True)
        self._write_bytes(self.meta_path, json.dumps({"format": FORMAT, **meta}, indent=1).encode())

    # --- writing ---------------------------------------------------------------------------

    def _data_path(self, table: str, kind: str, job_id: str) -> Path:
        """Where a job's file of ``table`` lives."""
        return self.root / table / f"kind={kind}" / f"{job_id}.parquet"

    def _atomic(self, dest: Path, write: Callable[[IO[bytes]], None]) -> None:
        """Write ``dest`` through a temporary file renamed into place (whole or not at all)."""
        self.tmp_dir.mkdir(parents=True, exist_ok=True)
        tmp = self.tmp_dir / f"{dest.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}"
        try:
            with open(tmp, "wb") as fh:
                write(fh)
                fh.flush()
                os.fsync(fh.fileno())
            dest.parent.mkdir(parents=True, exist_ok=True)
            os.replace(tmp, dest)
        finally:
            tmp.unlink(missing_ok=True)

    def _write_bytes(self, dest: Path, data: bytes) -> None:
        """Atomically write ``data`` to ``dest``."""
        self._atomic(dest, lambda fh: fh.write(data))

    def write_done(
        self,
        record: dict[str, Any],
        keys: dict[str, Any],
        frames: dict[str, pd.DataFrame],
    ) -> None:
        """Store a finished job: its table files, then its record (last).

        Parameters
        ----------
        record : dict
            Job-table record; needs ``job_id`` and ``kind``.
        keys : dict
            Values of the key columns (path, speed, seed, road_class, damping_ratio).
        frames : dict
            Table name -> values frame (x, y[, theta] and the moment columns).
        """
        job_id, kind = record["job_id"], record["kind"]
        for table in TABLES:
            arrow = _to_arrow(frames[table], {**keys, "job_id": job_id}, SCHEMAS[table])
            self._atomic(
                self._data_path(table, kind, job_id), lambda fh, t=arrow: _write_parquet(t, fh)
            )
        self._write_record(record)

    def write_failed(self, record: dict[str, Any]) -> None:
        """Store a failed job: remove any data files it left, then write its record."""
        for table in TABLES:
            self._data_path(table, record["kind"], record["job_id"]).unlink(missing_ok=True)
        self._write_record(record)

    def _write_record(self, record: dict[str, Any]) -> None:
        """Atomically write the job-table record."""
        text = json.dumps(record, indent=1, default=_json_default)
        self._write_bytes(self.jobs_dir / f"{record['job_id']}.json", text.encode())

    def clean(self) -> None:
        """Drop temporary files and data files of jobs that are not done (an interrupted run)."""
        shutil.rmtree(self.tmp_dir, ignore_errors=True)
        done = self.done_ids()
        for table in TABLES:
            for f in (self.root / table).glob("kind=*/*.parquet"):
                if f.stem not in done:
                    f.unlink()

    def tidy(self) -> None:
        """Remove the temporary directory if nothing is left in it (end of a launch)."""
        if self.tmp_dir.is_dir() and not any(self.tmp_dir.iterdir()):
            self.tmp_dir.rmdir()

    # --- reading ---------------------------------------------------------------------------

    def records(self) -> list[dict[str, Any]]:
        """All job-table records."""
        if not self.jobs_dir.is_dir():
            return []
        paths = sorted(self.jobs_dir.glob("*.json"))
        return [json.loads(p.read_text(encoding="utf-8")) for p in paths]

    def done_ids(self) -> set[str]:
        """Ids of the jobs that are done and whose data files are all present."""
        return {
            r["job_id"]
            for r in self.records()
            if r.get("status") == "done"
            and all(self._data_path(t, r["kind"], r["job_id"]).is_file() for t in TABLES)
        }

    def envelopes(
        self, filters: list | None = None, columns: list[str] | None = None
    ) -> pd.DataFrame:
        """Per-node envelopes (x, y in m; moments in kN m/m), as ``pandas.read_parquet`` reads them.

        Parameters
        ----------
        filters : list of tuples, optional
            pyarrow filters, e.g. ``[("path", "==", "1"), ("kind", "==", "static")]``.
        columns : list of str, optional
        """
        return self._read("envelopes", filters, columns)

    def planes(self, filters: list | None = None, columns: list[str] | None = None) -> pd.DataFrame:
        """Per-node, per-plane envelopes (theta in degrees; m_n, m_nt in kN m/m)."""
        return self._read("planes", filters, columns)

    def _read(self, table: str, filters: list | None, columns: list[str] | None) -> pd.DataFrame:
        """Read a table; an empty frame with its columns when the store has no rows yet."""
        directory = self.root / table
        if not any(directory.glob("kind=*/*.parquet")):
            empty = SCHEMAS[table].empty_table().append_column("kind", pa.array([], pa.string()))
            frame = empty.to_pandas()
            return frame if columns is None else frame[columns]
        return pd.read_parquet(directory, filters=filters, columns=columns)

    def jobs(self, params: bool = False) -> pd.DataFrame:
        """The job table: one row per finished job (identity, keys, status, reason, timings, ...).

        Parameters
        ----------
        params : bool
            Also give the full physical parameters as columns ``bridge.*``, ``vehicle.*``,
            ``solver.*``, ``road.*``.
        """
        recs = self.records()
        frame = pd.DataFrame([{k: v for k, v in r.items() if k != "params"} for r in recs])
        if params and recs:
            flat = pd.json_normalize([r.get("params", {}) for r in recs])
            frame = pd.concat([frame, flat], axis=1)
        if frame.empty:
            return frame
        return frame.sort_values(["kind", "path", "speed", "seed"], ignore_index=True)

    def status(self) -> pd.DataFrame:
        """Per scenario: planned, done, failed and remaining job counts."""
        planned = pd.DataFrame(self.meta()["planned"])
        state = {r["job_id"]: r.get("status") for r in self.records()}
        planned["status"] = planned["job_id"].map(state).fillna("remaining")
        keys = [k for k in SCENARIO_KEYS if k in planned.columns]
        counts = (
            pd.crosstab(
                [planned[k].fillna("-") for k in keys], planned["status"]
            )
            .reindex(columns=["done", "failed", "remaining"], fill_value=0)
            .reset_index()
        )
        counts.insert(len(keys), "planned", counts[["done", "failed", "remaining"]].sum(axis=1))
        counts.columns.name = None
        return counts


def _to_arrow(frame: pd.DataFrame, keys: dict[str, Any], schema: pa.Schema) -> pa.Table:
    """Table of ``schema``: key columns repeated, values from ``frame``, absent ones null."""
    n = len(frame)
    columns = []
    for fld in schema:
        if fld.name in keys:
            value = keys[fld.name]
            if value is None:
                columns.append(pa.nulls(n, fld.type))
            else:
                columns.append(pa.array([value] * n, fld.type))
        elif fld.name in frame.columns:
            columns.append(pa.array(frame[fld.name].to_numpy(), fld.type))
        else:
            columns.append(pa.nulls(n, fld.type))
    return pa.Table.from_arrays(columns, schema=schema)


def _write_parquet(table: pa.Table, fh: IO[bytes]) -> None:
    """Write Parquet: keys dictionary-encoded, moments byte-stream-split (lossless, ~half size)."""
    values = [c for c in table.column_names if c in _VALUES]
    keys = [c for c in table.column_names if c not in _VALUES]
    pq.write_table(
        table, fh, compression="zstd", use_dictionary=keys, use_byte_stream_split=values
    )


def _json_default(value: Any) -> Any:
    """numpy scalars in records -> Python scalars."""
    if hasattr(value, "item"):
        return value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def open_store(path: str | os.PathLike[str]) -> Store:
    """Open an existing campaign store for reading.

    Raises
    ------
    StoreError
        The directory is not a campaign store.
    """
    store = Store(path)
    if not store.exists():
        raise StoreError(f"{store.root}: not a campaign store (no {META})")
    return store

