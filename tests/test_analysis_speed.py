"""The faster paths of the statistics give the reference paths' numbers exactly.

* The compiled one-pass maxima of :func:`campaign.analysis.amplification.amplification`
  (``with_daf=False``) against its numpy code: the same float64 division, ties to the first
  node as ``numpy.argmax``; the reference is the definition of DAF and FDAF (the study's,
  restated in :mod:`campaign.analysis.amplification`).
* The grid decoded once (:class:`campaign.store.reading.SharedColumns`): the same tables as a
  plain read, a file with another grid decoded as its own, and a damaged grid chunk refused.
* The group numbers of the seed statistics (:func:`campaign.analysis.statistics.group_codes`)
  against pandas' ``groupby(...).ngroup()``; factor rows with per-orientation columns held once
  (:func:`campaign.analysis.factors.rows_frame`) against the same rows written out per job;
  job records sharing equal ``params`` (:func:`campaign.store.layout.compact_records`).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from campaign.analysis.amplification import STATIC_FLOOR, amplification
from campaign.analysis.factors import FactorRows, rows_frame
from campaign.analysis.statistics import group_codes
from campaign.errors import StoreError
from campaign.physics.compiled import kernels
from campaign.store.layout import compact_records, parquet_options
from campaign.store.reading import SharedColumns, read_checked

FIELDS = ("static_max", "static_arg", "total_max", "total_arg", "fdaf", "daf_ref", "daf_max",
          "daf_arg")


def _magnitudes(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Static (T, N) and total (J, T, N) with ties, nodes below the DAF guard, an orientation
    whose static is below the floor and one with a negative static maximum."""
    static = rng.integers(0, 6, size=(5, 40)).astype(float)  # integers: many ties
    static[1] = STATIC_FLOOR / 2  # no DAF or FDAF defined
    static[2] = -rng.random(40)  # 'hogging' sense of a sagging moment: nothing defined
    static[3, :20] = 0.004  # below 1 % of the largest: no DAF there
    total = rng.integers(-2, 9, size=(7, 5, 40)).astype(float)
    total[:, 4] += rng.random((7, 40))  # distinct values as well
    return static, total


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_compiled_maxima_equal_the_numpy_definition(seed):
    static, total = _magnitudes(np.random.default_rng(seed))
    assert kernels.enabled()
    fast = amplification(static, total, 0.01, with_daf=False)
    ref = amplification(static, total, 0.01)
    assert fast.daf is None and ref.daf is not None
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(fast, name), getattr(ref, name), err_msg=name)
    # the largest DAF is the largest of the per-node DAF, at its first node
    filled = np.where(np.isnan(ref.daf), -np.inf, ref.daf)
    np.testing.assert_array_equal(ref.daf_arg, filled.argmax(axis=-1))


def test_without_daf_the_numpy_code_gives_the_same_fields(numpy_kernels):
    static, total = _magnitudes(np.random.default_rng(5))
    fast, ref = amplification(static, total, with_daf=False), amplification(static, total)
    assert fast.daf is None
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(fast, name), getattr(ref, name), err_msg=name)


def test_non_finite_totals_take_the_numpy_code():
    static, total = _magnitudes(np.random.default_rng(3))
    total[0, 4, 7] = np.nan
    fast, ref = amplification(static, total, with_daf=False), amplification(static, total)
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(fast, name), getattr(ref, name), err_msg=name)


def _plane_file(path, x: np.ndarray, seed: int) -> None:
    """A small planes-like file written with the store's writer options."""
    rng = np.random.default_rng(seed)
    n = x.size
    table = pa.table({"x": x, "y": np.repeat(np.arange(n // 4, dtype=float), 4)[:n],
                      "theta": pa.array(np.arange(n) % 180, pa.int16()),
                      "mn_max": pa.array(rng.random(n), pa.float32())})
    pq.write_table(table, path, **parquet_options(table.column_names))


def test_shared_grid_reads_the_same_tables_and_decodes_a_different_grid(tmp_path):
    x = np.tile(np.arange(8, dtype=float) / 2, 50)
    other = x + 0.25
    paths = [tmp_path / f"{i}.parquet" for i in range(4)]
    for i, p in enumerate(paths):
        _plane_file(p, other if i == 2 else x, i)
    cols = ["x", "y", "theta", "mn_max"]
    shared = SharedColumns(["x", "y", "theta"])
    got = [read_checked(p, None, cols, tmp_path, shared) for p in paths]
    for p, table in zip(paths, got, strict=True):
        plain = pq.read_table(p, columns=cols)
        assert table.column_names == cols
        for c in cols:
            assert table.column(c).equals(plain.column(c)), (p.name, c)
    np.testing.assert_array_equal(got[2].column("x").to_numpy(), other)
    # the files of the first grid share its decoded columns; the other grid has its own
    def address(table: pa.Table) -> int:
        return table.column("x").chunks[0].buffers()[1].address

    assert address(got[1]) == address(got[3]) == address(got[0])
    assert address(got[2]) != address(got[0])


def test_a_damaged_grid_chunk_is_refused_not_reused(tmp_path):
    x = np.tile(np.arange(8, dtype=float) / 2, 50)
    first, second = tmp_path / "a.parquet", tmp_path / "b.parquet"
    _plane_file(first, x, 0)
    _plane_file(second, x, 1)
    meta = pq.ParquetFile(second).metadata.row_group(0).column(0)  # the x chunk
    data = bytearray(second.read_bytes())
    data[meta.dictionary_page_offset + meta.total_compressed_size - 2] ^= 0xFF  # page data
    second.write_bytes(bytes(data))
    shared = SharedColumns(["x", "y", "theta"])
    read_checked(first, None, ["x", "y", "theta", "mn_max"], tmp_path, shared)
    with pytest.raises(StoreError, match="b.parquet"):
        read_checked(second, None, ["x", "y", "theta", "mn_max"], tmp_path, shared)


def test_a_non_finite_static_takes_the_numpy_code():
    static, total = _magnitudes(np.random.default_rng(4))
    static[0, 3] = np.inf
    fast, ref = amplification(static, total, with_daf=False), amplification(static, total)
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(fast, name), getattr(ref, name), err_msg=name)


def test_group_codes_number_the_groups_as_pandas_does():
    # Strings, floats with NaN, integers and missing labels: the same numbering as the
    # group-by (sorted keys, a missing key last), so the bootstrap sees the same samples.
    rng = np.random.default_rng(5)
    n = 5000
    frame = pd.DataFrame({
        "path": rng.choice(["1", "2", "10"], n),
        "speed": rng.choice([15.0, 20.0, 25.0], n),
        "road": pd.array(rng.choice(["A", "B", None], n), dtype="str"),
        "seed": rng.integers(0, 4, n),
        "theta": np.where(rng.random(n) < 0.2, np.nan, rng.integers(0, 180, n).astype(float)),
    })
    by = list(frame.columns)
    want = frame.groupby(by, dropna=False, sort=True, observed=True).ngroup().to_numpy()
    assert np.array_equal(group_codes(frame, by), want)
    assert np.array_equal(group_codes(frame, ["theta"]),
                          frame.groupby("theta", dropna=False, sort=True).ngroup().to_numpy())


def test_per_orientation_columns_are_tiled_per_job():
    # A column of `repeat` values (the static maxima per orientation) stands for the same
    # values in every job; the frame equals the one of columns written out per job.
    meta = pd.DataFrame({"job_id": ["a", "b", "c"], "seed": [0, 1, 2]})
    theta, static = np.array([0.0, 1.0]), np.array([5.0, 6.0])
    total = np.arange(6.0)
    short = rows_frame([FactorRows(meta, 2, {"moment": "m", "theta": theta, "static": static,
                                             "total": total})])
    full = rows_frame([FactorRows(meta, 2, {"moment": "m", "theta": np.tile(theta, 3),
                                            "static": np.tile(static, 3), "total": total})])
    pd.testing.assert_frame_equal(short, full, check_exact=True)
    assert short["static"].tolist() == [5.0, 6.0] * 3 and short["job_id"].tolist() == list("aabbcc")


def test_records_share_equal_params():
    # Equal parameter mappings are held once; different ones stay apart; the records' values
    # are unchanged.
    recs = [{"job_id": str(i), "params": {"bridge": {"span": 9.0 + (i % 2)}}} for i in range(6)]
    recs.append({"job_id": "x"})
    shared = list(compact_records(dict(r, params=dict(r["params"])) if "params" in r else dict(r)
                               for r in recs))
    assert shared == recs
    assert len({id(r["params"]) for r in shared if "params" in r}) == 2


def test_records_read_from_json_are_held_compactly():
    # Records read one JSON file each hold their own keys and texts: compacted, every key and
    # text is one object across the records and equal scenario mappings are held once, with
    # the values unchanged.
    import json

    texts = [json.dumps({"job_id": f"j{i}", "status": "done", "scenario": {"path": "1",
                         "speed": 15.0 + (i % 2)}, "files": {"planes": {"size": i}}})
             for i in range(6)]
    recs = list(compact_records(json.loads(t) for t in texts))
    assert recs == [json.loads(t) for t in texts]
    assert len({id(k) for r in recs for k in r if k == "status"}) == 1
    assert len({id(r["status"]) for r in recs}) == 1
    assert len({id(r["scenario"]) for r in recs}) == 2
    assert len({id(k) for r in recs for k in r["files"]["planes"]}) == 1
