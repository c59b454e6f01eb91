"""The GIL is released while Rust steps: a second Python thread enters and leaves another
environment's step while the first thread is still inside a long one (a master's 30-step
option). Were the GIL held, the second thread could not even start before the first call
returned."""

from __future__ import annotations

import threading
import time

import numpy as np

import pirate_hrl


def test_another_thread_steps_while_a_long_step_runs() -> None:
    master = pirate_hrl.make_master(state_set="visual", scenario="straight-2m")
    master.reset(seed=0)
    short = pirate_hrl.make("straight-2m", "kinematic")
    short.reset(seed=0)
    inside = threading.Event()
    times: dict[str, float] = {}

    def long_step() -> None:
        inside.set()
        master.step(0)  # Clamp Drive for 30 control steps
        times["long_done"] = time.perf_counter()

    def short_step() -> None:
        inside.wait()
        time.sleep(0.002)
        short.step(np.zeros(12))
        times["short_done"] = time.perf_counter()

    threads = [threading.Thread(target=long_step), threading.Thread(target=short_step)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert times["short_done"] < times["long_done"], times
