"""One key, one skill: the same inputs give the same artifact bytes at any BLAS thread count."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

FIT = """
import json, sys
from pathlib import Path
from cutpipe.core.artifacts import Store, open_artifact
from cutpipe.core.config import Config
from cutpipe.learn.run import run_fit
from threadpoolctl import threadpool_info
skill, _ = run_fit(Store(Path(sys.argv[2])), Path(sys.argv[1]), Config())
threads = max(i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas")
print(json.dumps({"name": skill.path.name, "hash": skill.content_hash, "threads": threads}))
"""


@pytest.fixture(scope="module")
def aligned(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from tests.learn.synthetic import aligned_arrays, write_aligned

    return write_aligned(tmp_path_factory.mktemp("one_key"), aligned_arrays(7, 3, 300)).path


def _fit(aligned: Path, store: Path, threads: int) -> dict[str, object]:
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join(sys.path),
        "OPENBLAS_NUM_THREADS": str(threads),
        "OMP_NUM_THREADS": str(threads),
    }
    out = subprocess.run(
        [sys.executable, "-c", FIT, str(aligned), str(store)],
        env=env, capture_output=True, text=True, check=True, timeout=600,
    )  # fmt: skip
    result: dict[str, object] = json.loads(out.stdout.strip().splitlines()[-1])
    return result


def test_the_fit_gives_the_same_skill_at_one_and_two_blas_threads(aligned, tmp_path) -> None:
    """Two processes, one at 1 and one at 2 OpenBLAS threads (outside the stage: the stage
    itself runs its numerics on one), write the same skill folder with the same content
    hash, the variable-impedance part (the GPR's hyper-parameters) included."""
    one = _fit(aligned, tmp_path / "one", 1)
    two = _fit(aligned, tmp_path / "two", 2)
    assert two["threads"] == 2  # the process did run with two threads outside the stage
    assert (one["name"], one["hash"]) == (two["name"], two["hash"])
    for name in ("skill.npz", "vic.npz"):
        a = (tmp_path / "one" / str(one["name"]) / name).read_bytes()
        assert a == (tmp_path / "two" / str(two["name"]) / name).read_bytes()
