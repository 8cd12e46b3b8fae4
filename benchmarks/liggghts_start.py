"""What one LIGGGHTS start costs, with and without granflow's singleton MPI settings.

A probe of an h_stop chain starts LIGGGHTS twice a 0.49 s segment (the segment, then the
read-back of its restart), so a start's fixed cost is paid thousands of times a run. This
starts a one-rank LIGGGHTS on an input that only sets its units, alternately with this
process's environment and with ``granflow.engine.liggghts_run.environment(1)`` (Open MPI's
singleton without its daemon, in-process transports), side by side in one run, and prints
the median wall and CPU seconds of each::

    PYTHONPATH=src .venv/bin/python benchmarks/liggghts_start.py [--repeats 9]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

from granflow.engine import liggghts_run


def one_start(input_file: Path, env: dict[str, str]) -> tuple[float, float]:
    """Wall and CPU seconds (children's user + system) of one LIGGGHTS start."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([liggghts_run.executable(), "-in", str(input_file), "-log", "none",
                    "-echo", "none", "-nocite"], env=env, check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=9)
    args = ap.parse_args()
    plain = {k: v for k, v in os.environ.items() if k not in liggghts_run.SINGLETON_MPI}
    envs = {"default Open MPI": plain, "granflow's singleton": liggghts_run.environment(1, plain)}
    with tempfile.TemporaryDirectory() as tmp:
        input_file = Path(tmp) / "units.in"
        input_file.write_text("units si\n")
        times: dict[str, list[tuple[float, float]]] = {name: [] for name in envs}
        for _ in range(args.repeats):
            for name, env in envs.items():
                times[name].append(one_start(input_file, env))
    print(f"| LIGGGHTS start ({args.repeats} each, alternating) | median wall (s) | "
          "median CPU (s) |\n|---|---|---|")
    for name, got in times.items():
        print(f"| {name} | {statistics.median(w for w, _ in got):.3f} | "
              f"{statistics.median(c for _, c in got):.3f} |")


if __name__ == "__main__":
    main()
