"""`cutpipe run` on the sample pipeline, cold and cached; `make -C pipelines` -j1 vs -j2.

    .venv/bin/python bench/bench_run.py
Each measurement uses a fresh temporary store (the repository's out/ is not touched).
"""

from __future__ import annotations

import shutil
import subprocess
import tempfile
import time
from pathlib import Path

CUTPIPE = str(Path(".venv/bin/cutpipe").resolve())


def timed(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        store = Path(tmp) / "store"
        run = [CUTPIPE, "run", "sample_data/pipeline.toml", "--out", str(store), "-q"]
        print(f"cutpipe run, cold:   {timed(run):6.1f} s")
        print(f"cutpipe run, cached: {timed(run):6.1f} s")
        for jobs in (1, 2):
            shutil.rmtree(store, ignore_errors=True)
            shutil.rmtree("pipelines/.stamps", ignore_errors=True)
            make = [
                "make",
                "-C",
                "pipelines",
                f"-j{jobs}",
                "all",
                f"STORE={store}",
                f"CUTPIPE={CUTPIPE}",
            ]
            print(f"make -C pipelines -j{jobs} all (2 scenarios, cold): {timed(make):6.1f} s")
        shutil.rmtree("pipelines/.stamps", ignore_errors=True)


if __name__ == "__main__":
    main()
