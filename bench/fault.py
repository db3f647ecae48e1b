"""How soon the robot stops when the study server dies mid-trial (issue 5: within 0.5 s).

Runs the real `hallway serve` with the simulated robot driving a trial, kills the server with SIGKILL (no
shutdown code runs), and reads the controller process's own record of the moment it stopped the robot
(``controller.log``, written right after the zero twist). Prints one JSON object as the last line:
{"robot_stop_after_server_kill_ms": [x, ...], "max_ms": x}. Slowness is reported, never failed.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tests.server.test_serve_faults import Served, _exited, _participant_at_trial_one, _wait, free_port  # noqa: E402


def once() -> float:
    folder = Path(tempfile.mkdtemp(prefix="bench-fault-"))
    served = Served(folder, free_port())
    try:
        participant = _participant_at_trial_one(served)
        client = served.client
        trial = client.post(f"/api/participants/{participant}/trials", json={}).json()
        client.post(f"/api/trials/{trial['id']}/start").raise_for_status()
        client.post("/api/robot/go")
        _wait(lambda: client.get("/api/robot").json()["last"].get("v", 0) > 0.1, 30, "the robot driving")
        controller = client.get("/api/robot").json()["pid"]
        killed = time.time()
        served.process.kill()
        served.process.wait(timeout=10)
        _wait(lambda: _exited(controller), 10, "the controller process to exit")
    finally:
        served.stop()
    log = [json.loads(line) for line in (folder / "data" / "controller.log").read_text().splitlines()]
    lost = next(record for record in log if record["event"] == "server_lost")
    if lost["robot"]["v_cmd"] != 0.0 or lost["robot"]["omega_cmd"] != 0.0:
        raise RuntimeError(f"the robot was not stopped: {lost['robot']}")
    return (lost["wall"] - killed) * 1e3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args()
    times = [round(once(), 1) for _ in range(args.runs)]
    print(json.dumps({"robot_stop_after_server_kill_ms": times, "max_ms": max(times)}))


if __name__ == "__main__":
    main()
