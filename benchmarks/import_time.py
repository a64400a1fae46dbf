"""Start-up of one Python process of this project with and without the venv's compiled bytecode.

Every sweep starts a driver, Ray's helper processes and one process per simulator worker, policy replica and
masker, and each of them imports torch, Ray and ManiSkill. Where nothing compiled the installed packages to
bytecode (uv does not unless asked: `scripts/setup.sh` asks) and ``PYTHONDONTWRITEBYTECODE`` is set (as on
this lab's machines), each process compiles those modules from source again, every time. The two ways are
timed alternately in one run (these machines are noisy):
- ``compiled``: the venv's ``__pycache__`` (what `scripts/setup.sh` leaves);
- ``source``: ``-X pycache_prefix`` pointed at an empty folder, so no compiled file is found and none is
  written (``-B``): what an uncompiled venv costs.

    python benchmarks/import_time.py [--rounds 3] [--modules torch,ray,mani_skill.envs]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time


def timed(args: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run(args, check=True, capture_output=True)
    return time.perf_counter() - start


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--modules", default="torch,ray,mani_skill.envs")
    args = ap.parse_args()
    code = f"import {args.modules}"
    times: dict[str, list[float]] = {"compiled": [], "source": []}
    with tempfile.TemporaryDirectory() as empty:
        ways = {"compiled": [sys.executable, "-B", "-c", code],
                "source": [sys.executable, "-B", "-X", f"pycache_prefix={empty}", "-c", code]}
        timed(ways["compiled"])  # the page cache warm for both
        for _ in range(args.rounds):
            for way, cmd in ways.items():
                times[way].append(timed(cmd))
    print(f"import {args.modules}, {args.rounds} rounds, alternating")
    for way, t in times.items():
        print(f"  {way:8s} median {statistics.median(t):6.2f} s  ({', '.join(f'{x:.2f}' for x in t)})")
    print(f"  source / compiled: {statistics.median(times['source']) / statistics.median(times['compiled']):.2f}x")


if __name__ == "__main__":
    main()
