"""Helpers the store tests share: canonical table order, store comparison, and whether a killed
process group is gone."""

from __future__ import annotations

import os
from pathlib import Path

import pandas as pd

from campaign import api

SMOKE = Path(__file__).resolve().parents[1] / "configs" / "smoke.yaml"
KEYS = {"envelopes": ["kind", "job_id", "x", "y"], "planes": ["kind", "job_id", "x", "y", "theta"]}
"""Columns that identify a row of each table (a crossing's own static rows are under its id in
the static partition)."""


def read_table(store: Path, table: str) -> pd.DataFrame:
    """A store table with its rows in a canonical order."""
    df = pd.read_parquet(store / table)
    df["kind"] = df["kind"].astype(str)
    return df.sort_values(KEYS[table], ignore_index=True)


def assert_same_store(a: Path, b: Path) -> None:
    """Same jobs (all done), same rows, bit-identical values, no duplicated row or job."""
    ja, jb = api.open_store(a).jobs(), api.open_store(b).jobs()
    assert sorted(ja["job_id"]) == sorted(jb["job_id"]) and (ja["status"] == "done").all()
    assert ja["job_id"].is_unique
    for table, keys in KEYS.items():
        ta, tb = read_table(a, table), read_table(b, table)
        assert not ta.duplicated(keys).any() and not tb.duplicated(keys).any()
        pd.testing.assert_frame_equal(ta, tb, check_exact=True)


def group_alive(pgid: int) -> bool:
    """True while a process of the process group ``pgid`` (a killed launch or report started
    in its own session, with its workers) is still there."""
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    return True
