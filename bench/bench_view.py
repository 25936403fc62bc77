"""`.rrd` write time per artifact kind, on a store (default: out/store after `make run`).

.venv/bin/python bench/bench_view.py [STORE]
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

from cutpipe.core.artifacts import open_artifact
from cutpipe.viz import write_rrd


def main() -> None:
    store = Path(sys.argv[1] if len(sys.argv) > 1 else "out/store")
    seen: dict[str, list[float]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for d in sorted(p for p in store.iterdir() if (p / "manifest.json").is_file()):
            art = open_artifact(d)
            t0 = time.perf_counter()
            res = write_rrd([art], Path(tmp) / f"{d.name}.rrd")
            dt = time.perf_counter() - t0
            seen.setdefault(art.kind, []).append(dt)
            print(f"{art.kind:12} {d.name}  {dt:6.3f} s  {res.bytes / 1e6:6.2f} MB")
    for kind, ts in seen.items():
        print(f"{kind:12} worst {max(ts):.3f} s over {len(ts)} artifact(s)")


if __name__ == "__main__":
    main()
