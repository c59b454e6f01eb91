"""Throughput of the native vector env from Python, against ``pirate bench``.

Steps ``k × threads`` environments on ``threads`` Rust threads (``k`` = ``--envs-per-thread``,
1 and 4 by default) with the action and scenario ``pirate bench`` uses (``eval-5-junction``,
seed 0, the clamped robot driving forward), for both state sets, and prints one JSON
object: environment steps per second from Python for each thread count and ``k`` (keys
``"THREADS"`` for one env per thread, ``"THREADSxK"`` otherwise), and, with ``--pirate PATH``,
``pirate bench --json``'s single-thread figures run in the same session, with the ratio of
each Python figure to the Rust one times the threads::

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


def rate(state_set: str, threads: int, per_thread: int, steps: int) -> float:
    """Environment steps per second of ``per_thread × threads`` envs on ``threads`` threads,
    over ``steps`` env steps per thread."""
    n = threads * per_thread
    venv = pirate_hrl.make_vec(
        n, "flat", threads=threads, scenario="eval-5-junction", state_set=state_set, max_steps=10**9
    )
    venv.reset(seed=[0] * n)
    actions = np.tile(DRIVE, (n, 1))
    vector_steps = max(1, steps // per_thread)
    start = time.perf_counter()
    for _ in range(vector_steps):
        venv.step(actions)
    return n * vector_steps / (time.perf_counter() - start)


def main() -> dict[str, Any]:
    """Measures and prints the figures."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument(
        "--steps", type=int, default=400, help="vector steps per measurement (as pirate bench's default)"
    )
    p.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    p.add_argument(
        "--envs-per-thread", type=int, nargs="+", default=[1, 4], help="sub-envs per thread (k)"
    )
    p.add_argument("--pirate", default=None, help="the pirate binary, to run `pirate bench --json` too")
    args = p.parse_args()
    out: dict[str, Any] = {"scenario": "eval-5-junction", "steps": args.steps, "python": {}}
    for threads in args.threads:
        for k in args.envs_per_thread:
            key = str(threads) if k == 1 else f"{threads}x{k}"
            out["python"][key] = {
                f"env_steps_per_s_{s}": round(rate(s, threads, k, args.steps))
                for s in ("kinematic", "visual")
            }
    if args.pirate:
        bench = json.loads(
            subprocess.run(
                [args.pirate, "bench", "--json"], capture_output=True, text=True, check=True
            ).stdout
        )
        out["pirate_bench"] = bench
        out["ratio_to_bench_times_threads"] = {
            t: {k: round(v / (bench[k] * int(t.split("x")[0])), 3) for k, v in figures.items()}
            for t, figures in out["python"].items()
        }
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
