#!/usr/bin/env python3
"""Cost of one Controller.step from Python on the Panda (7 joints, 6-D pose task, A_n(q) and
gravity/Coriolis from the URDF every tick), median over repeats, with timeit.

    python ucm-py/bench/step_bench.py [--json]

Budget (issue 14): at most 5 µs per step. Arguments are numpy float64 arrays, created once,
as a real-time loop would pass them; the state is held (the controller's work per tick does
not depend on it). The first step is excluded (warm-up). Each force source is timed twice:
returning a new torque array per call, and writing into a preallocated one (``out=``).
"""

import argparse
import json
import os
import statistics
import time
import timeit

import numpy as np

import ucm

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def bench(force_source: str, out: bool, number: int = 20_000, repeat: int = 15) -> dict:
    robot = ucm.Robot.from_urdf(os.path.join(REPO, "ucm-robots", "models", "panda.urdf"),
                                "panda_link0", "panda_link8", tool_offset=[0, 0, 0.1])
    q = np.array([0.0, -0.6, 0.0, -2.4, 0.0, 1.8, 0.785])
    qd = np.full(7, 0.01)
    x_ref = robot.task_coordinates(q, "pose")
    x_ref[2] -= 0.01
    xd, xdd = np.zeros(6), np.zeros(6)
    f_pos = np.array([10.0, 10.0, 5.0, 5.0, 5.0, 5.0])
    f_neg = -f_pos
    ctrl = ucm.Controller(robot, task="pose", dt=1e-3, q0=q, force_source=force_source)
    force = np.array([0.0, 0.0, -4.0, 0.0, 0.0, 0.0]) if force_source == "sensor" else None
    tau = np.zeros(7)
    if out:
        call = lambda: ctrl.step(q, qd, x_ref, xd, xdd, f_pos, f_neg, force, tau)  # noqa: E731
    else:
        call = lambda: ctrl.step(q, qd, x_ref, xd, xdd, f_pos, f_neg, force)  # noqa: E731
    call()
    assert np.all(np.isfinite(call())) and ctrl.fault is None
    wall = [t / number * 1e6 for t in timeit.repeat(call, number=number, repeat=repeat)]
    # CPU time of this process: on a loaded machine, wall time also counts the time the
    # scheduler gave to other processes.
    cpu = [t / number * 1e6 for t in timeit.repeat(call, timer=time.process_time,
                                                     number=number, repeat=repeat)]
    # The Rust tick alone, in this process, on the same inputs: the bindings' own cost is the
    # difference (CPU time, which the load does not inflate).
    rust = [t / number * 1e6 for t in timeit.repeat(lambda: ctrl._repeat_last_step(number),
                                                      timer=time.process_time, number=1,
                                                      repeat=repeat)]
    assert ctrl._repeat_last_step(1) == 0
    load = os.getloadavg()[0]
    return {"force_source": force_source, "out": out, "median_us": statistics.median(wall),
            "min_us": min(wall), "max_us": max(wall), "cpu_median_us": statistics.median(cpu),
            "cpu_min_us": min(cpu), "rust_tick_cpu_median_us": statistics.median(rust), "number": number, "repeat": repeat,
            "load_average_1min": load, "cpus": os.cpu_count()}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--json", action="store_true")
    a = p.parse_args()
    rows = [bench(s, o) for s in ("sensor", "rfob") for o in (False, True)]
    if a.json:
        print(json.dumps(rows))
        return
    for r in rows:
        how = "out=" if r["out"] else "new array"
        print(f"Panda Controller.step ({r['force_source']:6s}, {how:9s}): wall median {r['median_us']:.2f} µs "
              f"(min {r['min_us']:.2f}, max {r['max_us']:.2f}), CPU median {r['cpu_median_us']:.2f} µs "
              f"(min {r['cpu_min_us']:.2f}), of which the Rust tick {r['rust_tick_cpu_median_us']:.2f}; {r['repeat']} × {r['number']} calls, load average "
              f"{r['load_average_1min']:.1f} on {r['cpus']} CPUs")


if __name__ == "__main__":
    main()
