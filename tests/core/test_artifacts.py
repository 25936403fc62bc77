"""The artifact store: round trips, content addressing, atomicity, schema checks."""

import json
import os
import threading
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cutpipe.core.artifacts import ArtifactData, InputRef, Store, open_artifact
from cutpipe.core.errors import ArtifactError, SchemaVersionError
from cutpipe.core.kinds import KINDS


def wrench_table(n: int = 5, seed: int = 0) -> pa.Table:
    rng = np.random.default_rng(seed)
    cols = {"t_ns": np.arange(n, dtype=np.int64) * 1_000_000}
    for c in ("fx", "fy", "fz", "tx", "ty", "tz"):
        cols[c] = rng.normal(size=n)
    cols["frame_id"] = ["ft_sensor"] * n
    return pa.table(cols)


def data(seed: int = 0) -> ArtifactData:
    return ArtifactData("recording", tables={"wrench": wrench_table(seed=seed)}, report={"n": 5})


INPUTS = {"recording": InputRef("x.mcap", "a" * 64)}


def test_write_then_read_round_trips(tmp_path):
    art = Store(tmp_path).write(data(), key="k" * 64, params={"p": 1}, inputs=INPUTS)
    back = open_artifact(art.path, "recording")
    assert back.table("wrench").to_pydict() == wrench_table().to_pydict()
    m = back.manifest
    assert m["kind"] == "recording" and m["schema_version"] == KINDS["recording"].version
    assert m["params"] == {"p": 1} and m["inputs"]["recording"]["content_hash"] == "a" * 64
    fields = {f["name"]: f for f in m["tables"]["wrench"]["fields"]}
    assert fields["fx"]["unit"] == "N" and fields["fx"]["frame"] == "S"
    assert fields["tz"]["unit"] == "N*m" and fields["t_ns"]["dtype"] == "int64"


def test_same_inputs_and_params_reuse_the_artifact(tmp_path):
    store = Store(tmp_path)
    calls = []

    def compute():
        calls.append(1)
        return data()

    a, skipped_a = store.run("recording", {"p": 1}, INPUTS, compute)
    b, skipped_b = store.run("recording", {"p": 1}, INPUTS, compute)
    c, skipped_c = store.run("recording", {"p": 2}, INPUTS, compute)
    assert (skipped_a, skipped_b, skipped_c) == (False, True, False)
    assert a.path == b.path != c.path and len(calls) == 2


def test_same_data_gives_byte_identical_files_and_content_hash(tmp_path):
    a = Store(tmp_path / "a").write(data(), key="1" * 64, params={}, inputs=INPUTS)
    b = Store(tmp_path / "b").write(data(), key="1" * 64, params={}, inputs=INPUTS)
    assert a.content_hash == b.content_hash
    assert (a.path / "wrench.parquet").read_bytes() == (b.path / "wrench.parquet").read_bytes()
    c = Store(tmp_path / "c").write(data(seed=1), key="1" * 64, params={}, inputs=INPUTS)
    assert c.content_hash != a.content_hash


def test_failed_compute_leaves_no_partial_artifact_and_keeps_earlier_ones(tmp_path):
    store = Store(tmp_path)
    earlier, _ = store.run("recording", {"p": 1}, INPUTS, data)
    before = sorted(p.name for p in tmp_path.iterdir())

    bad = ArtifactData("recording", tables={"wrench": wrench_table().drop(["fx"])})
    with pytest.raises(ArtifactError, match="no column 'fx'"):
        store.run("recording", {"p": 2}, INPUTS, lambda: bad)
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    assert open_artifact(earlier.path).table("wrench").num_rows == 5


def test_reader_refuses_a_newer_schema_version(tmp_path):
    art = Store(tmp_path).write(data(), key="k" * 64, params={}, inputs=INPUTS)
    m = json.loads((art.path / "manifest.json").read_text())
    m["schema_version"] = 99
    (art.path / "manifest.json").write_text(json.dumps(m))
    with pytest.raises(SchemaVersionError, match="schema version 99 is newer than this cutpipe"):
        open_artifact(art.path)


def test_reader_refuses_an_unknown_kind_and_the_wrong_kind(tmp_path):
    art = Store(tmp_path).write(data(), key="k" * 64, params={}, inputs=INPUTS)
    with pytest.raises(ArtifactError, match="expected an artifact of kind skill, got recording"):
        open_artifact(art.path, "skill")
    m = json.loads((art.path / "manifest.json").read_text())
    m["kind"] = "banana"
    (art.path / "manifest.json").write_text(json.dumps(m))
    with pytest.raises(ArtifactError, match="unknown artifact kind 'banana'"):
        open_artifact(art.path)


def test_reader_detects_a_modified_data_file(tmp_path):
    art = Store(tmp_path).write(data(), key="k" * 64, params={}, inputs=INPUTS)
    pq.write_table(wrench_table(seed=3), art.path / "wrench.parquet")
    with pytest.raises(ArtifactError, match="does not match its manifest hash"):
        open_artifact(art.path)


def test_table_of_another_program_is_conformed_or_refused(tmp_path):
    art = Store(tmp_path).write(data(), key="k" * 64, params={}, inputs=INPUTS)
    # another writer: float32 forces, an extra column, columns in another order
    t = wrench_table()
    other = pa.table({"extra": [1] * 5, **{c: t.column(c) for c in reversed(t.column_names)}})
    other = other.set_column(
        other.column_names.index("fx"), "fx", other.column("fx").cast(pa.float32())
    )
    m = json.loads((art.path / "manifest.json").read_text())
    pq.write_table(other, art.path / "wrench.parquet")
    m = {"kind": m["kind"], "schema_version": m["schema_version"]}  # the other's manifest
    (art.path / "manifest.json").write_text(json.dumps(m))
    back = open_artifact(art.path).table("wrench")
    assert back.column_names == t.column_names and back.schema.field("fx").type == pa.float64()
    pq.write_table(
        other.set_column(other.column_names.index("fy"), "fy", pa.array(["a"] * 5)),
        art.path / "wrench.parquet",
    )
    with pytest.raises(ArtifactError, match="column 'fy' of table 'wrench' is string"):
        open_artifact(art.path).table("wrench")


@pytest.fixture
def npz_kind(monkeypatch):
    from cutpipe.core import kinds
    from cutpipe.core import spec as specs

    spec = specs.KindSpec(
        "testkind",
        1,
        (),
        npz=(
            specs.NpzSpec(
                "model",
                (
                    specs.ArraySpec("a", "float64", (-1,), "m"),
                    specs.ArraySpec("T", "float64", (4, 4)),
                    specs.ArraySpec("o", "int64", (2,), optional=True),
                ),
            ),
        ),
    )
    monkeypatch.setitem(kinds.KINDS, "testkind", spec)
    monkeypatch.setitem(kinds.READABLE_VERSIONS, "testkind", (1,))
    return spec


def test_npz_arrays_round_trip_without_pickles(tmp_path, npz_kind):
    d = ArtifactData("testkind", arrays={"model": {"a": np.arange(3.0), "T": np.eye(4)}})
    art = Store(tmp_path).write(d, key="k" * 64, params={}, inputs=INPUTS)
    back = open_artifact(art.path).arrays("model")
    assert np.array_equal(back["a"], np.arange(3.0)) and np.array_equal(back["T"], np.eye(4))
    assert art.manifest["npz"]["model"][0]["unit"] == "m"
    with pytest.raises(TypeError, match="dtype object"):
        Store(tmp_path / "x").write(
            ArtifactData("testkind", arrays={"model": {"a": np.array([{}], dtype=object)}}),
            key="j" * 64,
            params={},
            inputs=INPUTS,
        )


@pytest.mark.parametrize(
    ("arrays", "match"),
    [
        ({"a": np.arange(3.0)}, "no array 'T'"),
        ({"a": np.arange(3.0), "T": np.eye(3)}, r"array 'T' has shape \(3, 3\), expected \(4, 4\)"),
        ({"a": np.arange(3), "T": np.eye(4)}, "array 'a' is int64, expected float64"),
    ],
)
def test_npz_that_misses_its_spec_is_refused_and_nothing_written(tmp_path, npz_kind, arrays, match):
    with pytest.raises(ArtifactError, match=match):
        Store(tmp_path).write(
            ArtifactData("testkind", arrays={"model": arrays}),
            key="k" * 64,
            params={},
            inputs=INPUTS,
        )
    assert list(tmp_path.iterdir()) == []


def test_parallel_writers_of_one_key_leave_one_consistent_artifact(tmp_path):
    store = Store(tmp_path)
    results = []

    def job():
        results.append(store.write(data(), key="p" * 64, params={}, inputs=INPUTS))

    threads = [threading.Thread(target=job) for _ in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len({r.path for r in results}) == 1
    assert [p.name for p in tmp_path.iterdir()] == [results[0].path.name]
    assert open_artifact(results[0].path).table("wrench").num_rows == 5


@settings(max_examples=25, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    st.dictionaries(
        st.text(min_size=1, max_size=8),
        st.one_of(
            st.integers(),
            st.text(max_size=5),
            st.floats(allow_nan=False, allow_infinity=False),
            st.lists(st.integers(), max_size=3),
        ),
        max_size=4,
    )
)
def test_params_round_trip_and_key_is_deterministic(tmp_path, params):
    store = Store(tmp_path / str(abs(hash(json.dumps(params, sort_keys=True)))))
    a, _ = store.run("recording", params, INPUTS, data)
    b, skipped = store.run("recording", json.loads(json.dumps(params)), INPUTS, data)
    assert skipped and a.path == b.path and a.manifest["params"] == params


def test_input_hash_of_a_folder_sees_every_file(tmp_path):
    d = tmp_path / "bag2"
    d.mkdir()
    (d / "metadata.yaml").write_text("a")
    (d / "bag2_0.db3").write_bytes(b"x")
    h1 = InputRef.of_file(d).content_hash
    (d / "bag2_0.db3").write_bytes(b"y")
    assert InputRef.of_file(d).content_hash != h1
    os.rename(d / "bag2_0.db3", d / "other.db3")
    assert InputRef.of_file(d).content_hash != h1


def test_npz_bytes_are_deterministic_across_writes(tmp_path, npz_kind):
    import time

    d = ArtifactData("testkind", arrays={"model": {"a": np.arange(3.0), "T": np.eye(4)}})
    a = Store(tmp_path / "a").write(d, key="k" * 64, params={}, inputs=INPUTS)
    time.sleep(2.1)  # zip timestamps have a 2 s resolution
    b = Store(tmp_path / "b").write(d, key="k" * 64, params={}, inputs=INPUTS)
    assert (a.path / "model.npz").read_bytes() == (b.path / "model.npz").read_bytes()
    assert a.content_hash == b.content_hash


def _slow_job(root: str, marker: str) -> None:
    """A process that computes one key slowly and counts that it computed."""
    import time

    def compute():
        with open(marker, "a") as fh:
            fh.write("computed\n")
        time.sleep(0.5)
        return data()

    Store(Path(root)).run("recording", {"p": 1}, INPUTS, compute)


def test_two_processes_on_one_key_compute_it_once(tmp_path):
    import multiprocessing as mp

    ctx = mp.get_context("spawn")
    marker = tmp_path / "count.txt"
    jobs = [
        ctx.Process(target=_slow_job, args=(str(tmp_path / "s"), str(marker))) for _ in range(2)
    ]
    for j in jobs:
        j.start()
    for j in jobs:
        j.join()
    assert all(j.exitcode == 0 for j in jobs)
    assert marker.read_text().count("computed") == 1
    arts = [p for p in (tmp_path / "s").iterdir() if not p.name.startswith(".")]
    assert len(arts) == 1 and open_artifact(arts[0]).table("wrench").num_rows == 5
