"""Bench of ``cutpipe export lerobot``: export time per demo-minute against PyAV encoding alone.

Run: ``.venv/bin/python bench/bench_export.py [--store out/store] [--codec h264|av1] [--fps 50]
[--repeat N]`` (after ``make run``: the sample store's aligned set, 4 demos, two 960x540
cameras). With ``--repeat N`` both are run N times, alternating, and the best of each shown:
on a loaded machine one run of each can differ by half.

Figures:

- ``export``: the whole export (read the demos and containers, decode the images,
  encode both cameras, write the tables), seconds, and seconds per demo-minute;
- ``encode``: PyAV encoding alone of the same frames — the same images picked
  for the same frame times, decoded beforehand (untimed), only ``VideoFile.write``
  and ``close`` timed — in the same run;
- ``ratio``: export / encode; 1.0 would mean the export costs nothing but the encoding.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from cutpipe.export import ExportParams  # noqa: E402
from cutpipe.export.cameras import camera_sizes, frame_indices  # noqa: E402
from cutpipe.export.run import plan_export, write_export  # noqa: E402
from cutpipe.export.sources import camera_topics, read_camera_images  # noqa: E402
from cutpipe.export.video import VideoFile  # noqa: E402
from cutpipe.ingest.images import decode_rgb  # noqa: E402


def encode_only(plan, out: Path) -> float:  # type: ignore[no-untyped-def]
    """Seconds spent in PyAV encoding the frames the export encodes."""
    p = plan.params
    topics = [camera_topics(s.recording) for s in plan.sources]
    sizes = camera_sizes([s.recording for s in plan.sources], topics)
    spent = 0.0
    for cam, (h, w) in sizes.items():
        shape = (h + h % 2, w + w % 2, 3)
        video = VideoFile(out / f"{cam}.mp4", p.fps, shape[1], shape[0], p.codec, p.crf, p.gop)
        for src, ep, tops in zip(plan.sources, plan.episodes, topics, strict=True):
            images = read_camera_images(src.container, tops).get(cam) if src.container else None
            black = np.zeros(shape, np.uint8)
            idx = frame_indices(images.t_ns, ep.t_ns) if images else np.zeros(ep.length, int)
            decoded: dict[int, np.ndarray] = {}
            for i in idx.tolist():
                if i not in decoded:
                    img = decode_rgb(images.jobs[i]) if images else None
                    frame = black.copy()
                    if img is not None:
                        frame[:h, :w] = img
                    decoded = {i: frame}
                t0 = time.perf_counter()
                video.write(decoded[i])
                spent += time.perf_counter() - t0
        t0 = time.perf_counter()
        video.close()
        spent += time.perf_counter() - t0
    return spent


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--store", type=Path, default=Path("out/store"))
    ap.add_argument("--codec", default="h264", choices=["h264", "av1"])
    ap.add_argument("--fps", type=int, default=50)
    ap.add_argument("--repeat", type=int, default=1, help="runs of each; the best is shown")
    args = ap.parse_args()
    aligned = sorted(args.store.glob("aligned_set-*"))
    if not aligned:
        print(f"no aligned_set in {args.store}: run `make run` first (or pass --store)")
        return 1
    params = ExportParams(fps=args.fps, codec=args.codec)
    export_s, encode_s = [], []
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        for r in range(args.repeat):  # alternate, so that a change of machine load hits both
            t0 = time.perf_counter()
            plan = plan_export([aligned[0]], out / "ds", params)
            res = write_export(plan)
            export_s.append(time.perf_counter() - t0)
            encode_s.append(encode_only(plan, out))
            print(f"run {r + 1}: export {export_s[-1]:.2f} s, encode {encode_s[-1]:.2f} s")
    export, encode = min(export_s), min(encode_s)
    minutes = res.frames / args.fps / 60
    cams = ", ".join(res.videos)
    print(f"{aligned[0]}: {res.episodes} demos, {res.frames} frames at {args.fps} Hz "
          f"= {minutes:.2f} demo-minutes, cameras {cams}, codec {args.codec}")  # fmt: skip
    print(f"export  {export:7.2f} s   {export / minutes:7.2f} s per demo-minute")
    print(f"encode  {encode:7.2f} s   {encode / minutes:7.2f} s per demo-minute "
          "(PyAV alone, same frames)")  # fmt: skip
    print(f"ratio   {export / encode:7.2f}   export / encoding alone (best of {args.repeat})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
