"""How steady this machine is, measured with no project code, to read the other benchmarks' tails against.

A virtual machine's CPU can be taken away for milliseconds at a time by its host, or shared with other
guests so that everything runs slower for a while. No code avoids that, so every median, p99 and deadline
miss measured here includes it. Three figures show how much:

``speed``: the median time of a fixed piece of plain-Python arithmetic (100 000 loop iterations); runs of
a benchmark taken when this figure differs are not comparable.

``stalls``: a busy loop reads the clock for ``seconds`` and records each gap of more than 1 ms between
two readings (the process was not running): how often that happens, the share of time lost, the longest.

``paced_loop``: the real-time runner's pacing (sleep, then spin to the deadline, 20 Hz) around plain
Python arithmetic of a given length instead of a controller tick, with the same latency and miss
accounting as ``controller/runner.py``. Its p99 and misses are what the runner cannot beat on this machine.

``block``: a fixed block of plain Python of a given length (about one controller step) timed back to back;
its p99 over its median is the tail this machine adds to any sub-millisecond measurement of identical work.

Run alone it prints both as JSON; ``bench/sim.py``, ``bench/controller.py``, ``bench/server.py`` and
``bench/viewer.py`` include them in their own output.
"""

from __future__ import annotations

import argparse
import gc
import json
import time

import numpy as np

_GAP_S = 0.001


def speed(repeats: int = 50) -> float:
    """Median milliseconds of :func:`_work` over 100 000 iterations: how fast this machine is right now."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        _work(100_000)
        times.append(time.perf_counter() - t0)
    return round(float(np.median(times)) * 1e3, 3)


def machine(seconds: float = 10.0) -> dict[str, float | dict]:
    """``speed`` and ``stalls``, as every benchmark reports them next to its own figures."""
    return {"speed_ms": speed(), "stalls": stalls(seconds)}


def stalls(seconds: float = 10.0) -> dict[str, float]:
    """Gaps of more than 1 ms seen by a busy loop over ``seconds``."""
    gaps = []
    start = last = time.perf_counter()
    while last - start < seconds:
        now = time.perf_counter()
        if now - last > _GAP_S:
            gaps.append(now - last)
        last = now
    elapsed = last - start
    return {
        "seconds": round(elapsed, 1),
        "stalls_per_s": round(len(gaps) / elapsed, 2),
        "stalls_over_10ms_per_s": round(sum(g > 0.010 for g in gaps) / elapsed, 2),
        "stalled_fraction": round(sum(gaps) / elapsed, 4),
        "max_stall_ms": round(max(gaps, default=0.0) * 1e3, 1),
    }


def _work(iterations: int) -> int:
    total = 0
    for i in range(iterations):
        total += i * i
    return total


def _iterations_for(ms: float) -> int:
    """How many loop iterations of :func:`_work` take ``ms`` milliseconds here (median of a few tries)."""
    probe = 20_000
    tries = []
    for _ in range(7):
        t0 = time.perf_counter()
        _work(probe)
        tries.append(time.perf_counter() - t0)
    return max(1, int(probe * (ms / 1e3) / float(np.median(tries))))


def paced_loop(seconds: float = 60.0, work_ms: float = 2.0, rate_hz: float = 20.0) -> dict[str, float | int]:
    """The runner's pacing around ``work_ms`` of plain Python per tick: latency p50/p99 and deadline misses."""
    iterations = _iterations_for(work_ms)
    period = 1.0 / rate_hz
    spin = 0.002
    gc.collect()
    gc.freeze()
    t0 = time.monotonic()
    deadline = 0.0
    latencies, misses = [], 0
    while deadline < seconds:
        remaining = deadline - (time.monotonic() - t0)
        if remaining > spin:
            time.sleep(remaining - spin)
        while time.monotonic() - t0 < deadline:
            pass
        lateness = max(0.0, time.monotonic() - t0 - deadline)
        w0 = time.perf_counter()
        _work(iterations)
        latency = lateness + time.perf_counter() - w0
        latencies.append(latency * 1e3)
        deadline += period
        if latency > period:
            misses += 1
            deadline = max(deadline, time.monotonic() - t0)
    gc.unfreeze()
    lat = np.asarray(latencies)
    return {
        "duration_s": round(seconds, 1),
        "work_ms": work_ms,
        "p50_ms": round(float(np.percentile(lat, 50)), 3),
        "p99_ms": round(float(np.percentile(lat, 99)), 3),
        "deadline_misses": misses,
    }


def block(work_ms: float = 0.5, repeats: int = 2000) -> dict[str, float]:
    """Median and p99 of the same ``work_ms`` of plain Python timed ``repeats`` times in a row."""
    iterations = _iterations_for(work_ms)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        _work(iterations)
        times.append((time.perf_counter() - t0) * 1e3)
    median, p99 = float(np.median(times)), float(np.percentile(times, 99))
    return {"work_ms": work_ms, "median_ms": round(median, 3), "p99_ms": round(p99, 3),
            "p99_over_median": round(p99 / median, 2)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0, help="length of the paced loop")
    parser.add_argument("--work-ms", type=float, default=2.0, help="plain-Python work per tick")
    args = parser.parse_args()
    print(json.dumps({**machine(10.0), "block": block(), "paced_loop": paced_loop(args.seconds, args.work_ms)}))


if __name__ == "__main__":
    main()
