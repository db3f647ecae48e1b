"""A console virtual study on a running `hallway serve`: how long it takes, and what it costs the server.

The server runs as `hallway serve` in its own process (as `make run` starts it: simulated robot, controller
process, a local Ray with 2 CPUs for the virtual study). A console client logs in, then polls
``GET /api/robot`` every 50 ms, first with nothing running (``idle``), then while a virtual study of Study 1
runs (``during``), recording each answer's latency and the controller heartbeat's age the server reports
(the robot control's health: the supervisor's last word from the controller process). Prints one JSON
object as the last line: the job's wall time per phase, trials per second, and the latency / heartbeat
figures idle and during. Never fails for slowness.
"""

from __future__ import annotations

import argparse
import json
import socket
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import httpx  # noqa: E402
import numpy as np  # noqa: E402

from bench.machine import machine  # noqa: E402
from server.security import add_csrf_hook  # noqa: E402
from tests.server.serve_process import ServeProcess  # noqa: E402


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def _figures(latencies: list[float], heartbeats: list[float]) -> dict:
    lat = np.array(latencies) * 1000.0
    beat = np.array([h for h in heartbeats if h is not None]) * 1000.0
    return {
        "requests": int(lat.size),
        "latency_ms": {
            "p50": round(float(np.percentile(lat, 50)), 1),
            "p99": round(float(np.percentile(lat, 99)), 1),
            "max": round(float(lat.max()), 1),
        },
        "heartbeat_age_ms": {
            "p50": round(float(np.percentile(beat, 50)), 1) if beat.size else None,
            "p99": round(float(np.percentile(beat, 99)), 1) if beat.size else None,
            "max": round(float(beat.max()), 1) if beat.size else None,
        },
    }


def _until_listening(console: httpx.Client, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            if console.get("/tablet").status_code == 200:
                return
        except httpx.TransportError:
            time.sleep(0.2)
    raise RuntimeError("hallway serve is not listening")


def _sample(console: httpx.Client, latencies: list[float], heartbeats: list[float]) -> None:
    started = time.perf_counter()
    status = console.get("/api/robot").json()
    latencies.append(time.perf_counter() - started)
    heartbeats.append(status.get("heartbeat_age_s"))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="2 participants, 1 traversal, no figures")
    parser.add_argument("--participants", type=int, default=6)
    parser.add_argument("--traversals", type=int, default=2)
    parser.add_argument("--idle-s", type=float, default=10.0)
    args = parser.parse_args()
    participants, traversals = (2, 1) if args.quick else (args.participants, args.traversals)
    with tempfile.TemporaryDirectory(prefix="hallway-virtual-bench-") as folder:
        workdir = Path(folder)
        server = ServeProcess(workdir, _free_port(), f"sqlite:///{workdir / 'hallway.sqlite3'}")
        try:
            with httpx.Client(base_url=server.base, timeout=30.0) as console:
                add_csrf_hook(console)
                _until_listening(console)
                login = {"token": server.token, "username": "operator", "password": "operator-pass"}
                console.post("/api/auth/token", json=login).raise_for_status()
                deadline = time.monotonic() + 60
                while console.get("/api/robot").json()["process"] != "ready" and time.monotonic() < deadline:
                    time.sleep(0.2)
                idle_lat, idle_beat = [], []
                until = time.monotonic() + args.idle_s
                while time.monotonic() < until:
                    _sample(console, idle_lat, idle_beat)
                    time.sleep(0.05)
                body = {"participants": participants, "traversals": traversals, "figures": not args.quick}
                console.post("/api/studies/1/virtual-study", json=body).raise_for_status()
                started = time.monotonic()
                phases: dict[str, float] = {}
                run_lat, run_beat = [], []
                while True:
                    _sample(console, run_lat, run_beat)
                    job = console.get("/api/studies/1/virtual-study").json()["job"]
                    phases.setdefault(job["phase"], round(time.monotonic() - started, 1))
                    if not job["running"]:
                        break
                    time.sleep(0.05)
                wall = time.monotonic() - started
        finally:
            server.stop()
    simulate_s = phases.get("recording", wall) - phases.get("simulating", 0.0)
    result = {
        "participants": participants,
        "traversals": traversals,
        "phase": job["phase"],
        "error": job["error"],
        "trials": job["total"],
        "job_wall_s": round(wall, 1),
        "phase_started_s": phases,
        "trials_per_s_simulating": round(job["total"] / simulate_s, 3) if simulate_s > 0 else None,
        "idle": _figures(idle_lat, idle_beat),
        "during": _figures(run_lat, run_beat),
        "machine": machine(seconds=1.0),
    }
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
