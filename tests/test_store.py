"""Store: layout, atomic writes, resume bookkeeping, refusal of another campaign, pandas reads."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from campaign.errors import StoreError
from campaign.store.atomic import atomic_write
from campaign.store.compacted import visible_files
from campaign.store.layout import META, SCHEMAS
from campaign.store.store import Store, open_store


def _meta(h="h1", planned=()):
    return {"name": "t", "config_hash": h, "seeds": 1, "config": {}, "planned": list(planned)}


def _frames(scale: float, n: int = 4):
    x = np.arange(n, dtype=float)
    nodes = pd.DataFrame({"x": x, "y": 2 * x, **{c: scale * (x + 1) for c in
                                                 ("mx_max", "mx_min", "my_max", "my_min",
                                                  "mxy_max", "mxy_min")}})
    theta = np.repeat(np.array([0, 90], dtype=np.int16), n)
    planes = pd.DataFrame({"x": np.tile(x, 2), "y": np.tile(2 * x, 2), "theta": theta,
                           **{c: scale * np.arange(2 * n, dtype=float) for c in
                              ("mn_max", "mn_min", "mnt_max", "mnt_min")}})
    return {"envelopes": nodes, "planes": planes}


def _done(store, job_id, kind, path, speed, seed, scale=1.0):
    keys = {"path": path, "speed": speed, "seed": seed,
            "road_class": None if kind == "static" else "A", "damping_ratio": 0.03}
    record = {"job_id": job_id, "kind": kind, **keys, "status": "done", "reason": ""}
    store.write_done(record, keys, _frames(scale))


PLANNED = [
    {"job_id": "s1", "kind": "static", "path": "1", "speed": 0.0, "road_class": None,
     "damping_ratio": 0.03, "seed": -1},
    {"job_id": "t1", "kind": "total", "path": "1", "speed": 15.0, "road_class": "A",
     "damping_ratio": 0.03, "seed": 0},
    {"job_id": "t2", "kind": "total", "path": "2", "speed": 15.0, "road_class": "A",
     "damping_ratio": 0.03, "seed": 0},
    {"job_id": "t3", "kind": "total", "path": "2", "speed": 15.0, "road_class": "A",
     "damping_ratio": 0.03, "seed": 1},
]


@pytest.fixture
def store(tmp_path):
    st = Store(tmp_path / "s")
    st.prepare(_meta(planned=PLANNED))
    _done(st, "s1", "static", "1", 0.0, -1, scale=1.0)
    _done(st, "t1", "total", "1", 15.0, 0, scale=2.0)
    _done(st, "t2", "total", "2", 15.0, 0, scale=3.0)
    st.write_failed({"job_id": "t3", "kind": "total", "path": "2", "speed": 15.0, "seed": 1,
                     "status": "failed", "reason": "boom"})
    return st


def test_layout(store):
    root = store.root
    assert json.loads((root / META).read_text())["config_hash"] == "h1"
    assert sorted(p.relative_to(root).as_posix() for p in root.rglob("*.parquet")) == [
        f"{t}/kind={k}/{j}.parquet"
        for t in ("envelopes", "planes") for k, j in (("static", "s1"), ("total", "t1"),
                                                      ("total", "t2"))
    ]
    assert sorted(p.name for p in (root / "jobs").iterdir()) == ["s1.json", "t1.json", "t2.json",
                                                                 "t3.json"]
    assert not any((root / ".tmp").iterdir())


def test_pandas_query_as_written(store):
    df = pd.read_parquet(f"{store.root}/envelopes", filters=[("path", "==", "1")])
    assert sorted(set(df["job_id"])) == ["s1", "t1"] and set(df["path"]) == {"1"}
    assert set(SCHEMAS["envelopes"].names) | {"kind"} == set(df.columns)
    static = df[df["kind"] == "static"]
    assert (static["seed"] == -1).all() and (static["speed"] == 0.0).all()
    assert static["road_class"].isna().all()
    fast = pd.read_parquet(store.root / "envelopes", filters=[("speed", "==", 15.0),
                                                             ("kind", "==", "total")])
    assert sorted(set(fast["job_id"])) == ["t1", "t2"]
    assert np.allclose(fast.loc[fast["job_id"] == "t2", "mx_max"], 3.0 * np.arange(1, 5))
    planes = store.planes(filters=[("theta", "==", 90)])
    assert len(planes) == 3 * 4 and set(planes["theta"]) == {90}


def test_rewriting_a_job_never_duplicates_rows(store):
    _done(store, "t1", "total", "1", 15.0, 0, scale=5.0)
    df = store.envelopes(filters=[("job_id", "==", "t1")])
    assert len(df) == 4 and np.allclose(df["mx_max"], 5.0 * np.arange(1, 5))
    assert len(store.envelopes()) == 3 * 4


def test_done_ids_need_the_record_and_all_files(store):
    assert store.done_ids() == {"s1", "t1", "t2"}
    (store.root / "planes" / "kind=total" / "t2.parquet").unlink()
    assert store.done_ids() == {"s1", "t1"}


def test_clean_removes_temporaries_and_unfinished_jobs(store):
    # A run killed after a job's data files were renamed into place but before its record:
    _done(store, "t9", "total", "2", 15.0, 5)
    (store.jobs_dir / "t9.json").unlink()
    (store.tmp_dir / "half-written.parquet").write_bytes(b"PAR1 trunc")
    store.clean()
    assert not store.tmp_dir.exists()
    assert "t9" not in set(store.envelopes()["job_id"]) | set(store.planes()["job_id"])
    assert set(store.envelopes()["job_id"]) == {"s1", "t1", "t2"}


def test_a_failed_write_leaves_nothing(store):
    dest = store.root / "envelopes" / "kind=total" / "t5.parquet"

    def broken(fh):
        fh.write(b"partial")
        raise OSError("disk full")

    with pytest.raises(OSError):
        atomic_write(dest, broken, store.tmp_dir)
    assert not dest.exists() and not any(store.tmp_dir.iterdir())


def test_failed_job_removes_its_data_files(store):
    store.write_failed({"job_id": "t1", "kind": "total", "status": "failed", "reason": "x"})
    assert "t1" not in set(store.envelopes()["job_id"])
    assert store.done_ids() == {"s1", "t2"}


def test_jobs_and_status_tables(store):
    jobs = store.jobs()
    assert list(jobs["job_id"]) == ["s1", "t1", "t2", "t3"]
    assert jobs.set_index("job_id").loc["t3", "reason"] == "boom"
    status = store.status().set_index(["kind", "path"])
    assert status.loc[("static", "1"), ["planned", "done", "failed", "remaining"]].tolist() == [
        1, 1, 0, 0]
    assert status.loc[("total", "2"), ["planned", "done", "failed", "remaining"]].tolist() == [
        2, 1, 1, 0]
    (store.jobs_dir / "t3.json").unlink()
    assert store.status().set_index(["kind", "path"]).loc[("total", "2"), "remaining"] == 1


def test_same_campaign_is_kept_another_is_refused_unless_new_store(store):
    store.prepare(_meta("h1", PLANNED))
    assert store.done_ids() == {"s1", "t1", "t2"}
    with pytest.raises(StoreError, match="holds another campaign.*--new-store"):
        store.prepare(_meta("h2"))
    assert store.meta()["config_hash"] == "h1" and store.done_ids() == {"s1", "t1", "t2"}
    store.prepare(_meta("h2"), new_store=True)
    assert store.meta()["config_hash"] == "h2" and store.done_ids() == set()
    assert store.envelopes().empty and list(store.envelopes().columns)[:2] == ["path", "speed"]


def test_a_directory_that_is_not_a_store_is_never_used(tmp_path):
    (tmp_path / "mine.txt").write_text("precious")
    with pytest.raises(StoreError, match="not a campaign store"):
        Store(tmp_path).prepare(_meta(), new_store=True)
    assert (tmp_path / "mine.txt").read_text() == "precious"
    with pytest.raises(StoreError, match="not a campaign store"):
        open_store(tmp_path)
    Store(tmp_path / "empty").prepare(_meta())  # a new or empty directory is fine


def test_each_record_holds_the_size_and_blake3_hash_of_its_files(store):
    from blake3 import blake3

    rec = json.loads((store.jobs_dir / "t1.json").read_text())
    for table in ("envelopes", "planes"):
        data = store.data_path(table, "total", "t1").read_bytes()
        assert rec["files"][table] == {"size": len(data), "blake3": blake3(data).hexdigest()}
    assert "files" not in json.loads((store.jobs_dir / "t3.json").read_text())  # failed


def test_a_record_of_an_older_store_is_checked_with_its_sha256(store):
    # Stores written before BLAKE3 hold SHA-256 entries (FIPS 180-4): their files are read and
    # checked with SHA-256, and a flipped byte is still found.
    import hashlib

    from campaign.store.verify import verify_store

    want = store.read_job_tables("envelopes", ["t1"])["t1"]
    path = store.jobs_dir / "t1.json"
    rec = json.loads(path.read_text())
    for table in ("envelopes", "planes"):
        data = store.data_path(table, "total", "t1").read_bytes()
        rec["files"][table] = {"size": len(data), "sha256": hashlib.sha256(data).hexdigest()}
    path.write_text(json.dumps(rec))
    assert Store(store.root).read_job_tables("envelopes", ["t1"])["t1"].equals(want)
    assert verify_store(store.root).ok
    victim = store.data_path("envelopes", "total", "t1")
    raw = bytearray(victim.read_bytes())
    raw[len(raw) // 2] ^= 0xFF  # same size: only the hash tells
    victim.write_bytes(bytes(raw))
    with pytest.raises(StoreError, match="its SHA-256 is not the recorded one"):
        Store(store.root).read_job_tables("envelopes", ["t1"])
    assert not verify_store(store.root).ok


def test_files_encoded_elsewhere_are_stored_as_the_writer_would_encode_them(tmp_path):
    # A launch's workers encode each job's Parquet files and the writing process stores the
    # bytes: the same files, digests and row counts as when the writer encodes the frames.
    from campaign.store.writing import encode_parts

    keys = {"path": "1", "speed": 15.0, "seed": 0, "road_class": "A", "damping_ratio": 0.03}
    record = {"job_id": "t1", "kind": "total", **keys, "status": "done", "reason": ""}
    written = {}
    for name in ("here", "elsewhere"):
        st = Store(tmp_path / name)
        st.prepare(_meta(planned=PLANNED))
        if name == "here":
            written[name] = st.write_done(record, keys, _frames(2.0))
        else:
            parts = encode_parts(record, keys, _frames(2.0), {t: st.schema(t) for t in SCHEMAS})
            assert list(parts) == ["envelopes", "planes"]
            written[name] = st.write_done(record, encoded=parts)
        assert st.done_ids() == {"t1"}
    assert written["here"] == written["elsewhere"]
    here, elsewhere = open_store(tmp_path / "here"), open_store(tmp_path / "elsewhere")
    pd.testing.assert_frame_equal(here.envelopes(), elsewhere.envelopes())
    pd.testing.assert_frame_equal(here.planes(), elsewhere.planes())
    assert len(here.planes()) == 8


def test_encoded_parts_must_be_the_ones_the_record_names(tmp_path):
    from campaign.store.writing import encode_parts

    st = Store(tmp_path / "s")
    st.prepare(_meta(planned=PLANNED))
    keys = {"path": "1", "speed": 15.0, "seed": 0, "road_class": "A", "damping_ratio": 0.03}
    record = {"job_id": "t1", "kind": "total", **keys, "status": "done", "reason": ""}
    parts = encode_parts(record, keys, _frames(2.0), {t: st.schema(t) for t in SCHEMAS})
    del parts["planes"]
    with pytest.raises(ValueError, match="encoded parts"):
        st.write_done(record, encoded=parts)
    assert st.done_ids() == set()


def test_visible_files_are_in_path_order(tmp_path):
    # The listing is sorted by the paths' text (a tenth of the time of sorting the paths at
    # 3,600 files): the same order as sorting the paths, partitions and names alike.
    names = ["f3a9", "0b12", "a", "a-b", "a.b", "ab", "Z"]
    files = []
    for kind in ("total", "static"):
        (tmp_path / "envelopes" / f"kind={kind}").mkdir(parents=True)
        for n in names:
            files.append(tmp_path / "envelopes" / f"kind={kind}" / f"{n}.parquet")
            files[-1].write_bytes(b"")
    assert visible_files(tmp_path, "envelopes") == sorted(files)
