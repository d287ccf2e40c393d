#!/usr/bin/env python3
"""Cost of one Controller.step from Python on the Panda (7 joints, 6-D pose task, A_n(q) and
gravity/Coriolis from the URDF every tick), median over repeats, with timeit.

    python ucm-py/bench/step_bench.py [--json]

Budget (issue 14): at most 5 µs per step. Arguments are numpy float64 arrays, created once,
as a real-time loop would pass them; the state is held (the controller's work per tick does
not depend on it). The first step is excluded (warm-up).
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


def bench(force_source: str, number: int = 20_000, repeat: int = 15) -> dict:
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
    if force_source == "sensor":
        force = np.array([0.0, 0.0, -4.0, 0.0, 0.0, 0.0])
        call = lambda: ctrl.step(q, qd, x_ref, xd, xdd, f_pos, f_neg, force)  # noqa: E731
    else:
        call = lambda: ctrl.step(q, qd, x_ref, xd, xdd, f_pos, f_neg)  # noqa: E731
    call()
    wall = [t / number * 1e6 for t in timeit.repeat(call, number=number, repeat=repeat)]
    # CPU time of this process: on a loaded machine, wall time also counts the time the
    # scheduler gave to other processes.
    cpu = [t / number * 1e6 for t in timeit.repeat(call, timer=time.process_time,
                                                     number=number, repeat=repeat)]
    return {"force_source": force_source, "median_us": statistics.median(wall),
            "min_us": min(wall), "max_us": max(wall), "cpu_median_us": statistics.median(cpu),
            "cpu_min_us": min(cpu), "number": number, "repeat": repeat,
            "load_average_1min": os.getloadavg()[0], "cpus": os.cpu_count()}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--json", action="store_true")
    a = p.parse_args()
    rows = [bench("sensor"), bench("rfob")]
    if a.json:
        print(json.dumps(rows))
        return
    for r in rows:
        print(f"Panda Controller.step ({r['force_source']:6s}): wall median {r['median_us']:.2f} µs "
              f"(min {r['min_us']:.2f}, max {r['max_us']:.2f}), CPU median {r['cpu_median_us']:.2f} µs "
              f"(min {r['cpu_min_us']:.2f}); {r['repeat']} × {r['number']} calls, load average "
              f"{r['load_average_1min']:.1f} on {r['cpus']} CPUs")


if __name__ == "__main__":
    main()
