"""Throughput of the native vector env from Python, against ``pirate bench``.

Steps ``threads`` environments on ``threads`` Rust threads (one each) with the action and
scenario ``pirate bench`` uses (``eval-5-junction``, seed 0, the clamped robot driving
forward), for both state sets, and prints one JSON object: environment steps per second
from Python for each thread count, and, with ``--pirate PATH``, ``pirate bench --json``'s
single-thread figures run in the same session, with the ratio of each Python figure to the
Rust one times the threads::

    python python/examples/vector_throughput.py --pirate target/release/pirate
"""

from __future__ import annotations

import argparse
import json
import subprocess
import time
from typing import Any

import numpy as np

import pirate_hrl

#: ``pirate bench``'s action: both Vs clamped, every wheel driving forward.
DRIVE = np.array([1, 1, 1, 1, 1, 1, 0.3, 0.3, 0, 0.3, 0.3, 0], dtype=np.float32)


def rate(state_set: str, threads: int, steps: int) -> float:
    """Environment steps per second of ``threads`` envs on ``threads`` threads."""
    venv = pirate_hrl.make_vec(
        threads, "flat", threads=threads, scenario="eval-5-junction", state_set=state_set, max_steps=10**9
    )
    venv.reset(seed=[0] * threads)
    actions = np.tile(DRIVE, (threads, 1))
    start = time.perf_counter()
    for _ in range(steps):
        venv.step(actions)
    return threads * steps / (time.perf_counter() - start)


def main() -> dict[str, Any]:
    """Measures and prints the figures."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument(
        "--steps", type=int, default=400, help="vector steps per measurement (as pirate bench's default)"
    )
    p.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    p.add_argument("--pirate", default=None, help="the pirate binary, to run `pirate bench --json` too")
    args = p.parse_args()
    out: dict[str, Any] = {"scenario": "eval-5-junction", "steps": args.steps, "python": {}}
    for threads in args.threads:
        out["python"][str(threads)] = {
            f"env_steps_per_s_{s}": round(rate(s, threads, args.steps)) for s in ("kinematic", "visual")
        }
    if args.pirate:
        bench = json.loads(
            subprocess.run(
                [args.pirate, "bench", "--json"], capture_output=True, text=True, check=True
            ).stdout
        )
        out["pirate_bench"] = bench
        out["ratio_to_bench_times_threads"] = {
            t: {k: round(v / (bench[k] * int(t)), 3) for k, v in figures.items()}
            for t, figures in out["python"].items()
        }
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
