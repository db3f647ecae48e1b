"""The simulated Stretch and mocap in a process of their own, driven over DDS on loopback.

Safety end to end on the wire: a pose stream that goes silent stops the robot at the runner's next tick;
a controller process that dies stops it by the driver's command timeout.
"""

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from controller.links import make_link
from controller.links.ros_wire import STRETCH_DRIVER
from controller.runner import Runner, RunnerConfig
from controller.types import Command, Debug, Phase
from tests.controller.dds_peer import use_loopback, wait_for

ROOT = Path(__file__).resolve().parents[2]


class FakeStretchProcess:
    """``python -m controller.links.fake_stretch`` with its status lines collected as they come."""

    def __init__(self, domain: int, *args: str) -> None:
        env = {**os.environ, "PYTHONPATH": str(ROOT)}
        cmd = [sys.executable, "-m", "controller.links.fake_stretch", "--domain-id", str(domain), *args]
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True, env=env, cwd=ROOT)
        self.lines: list[dict] = []
        ready = json.loads(self.proc.stdout.readline())
        assert ready["ready"] is True and ready["domain_id"] == domain
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.lines.append(json.loads(line))

    def latest(self) -> dict:
        return self.lines[-1] if self.lines else {}

    def since(self, monotonic: float) -> list[dict]:
        return [s for s in list(self.lines) if s["monotonic"] >= monotonic]

    def close(self) -> None:
        self.proc.terminate()
        self.proc.wait(timeout=5)


@pytest.fixture(scope="module")
def domain():
    with pytest.MonkeyPatch.context() as monkeypatch:
        yield use_loopback(monkeypatch)


@pytest.fixture(scope="module")
def fake_process(domain):
    f = FakeStretchProcess(domain, "--go-after", "-1")  # one process for the module: it takes ~2 s to start
    yield f
    f.close()


@pytest.fixture
def fake(fake_process):
    """The shared fake, standing still and tracked when the test starts."""
    if fake_process.latest().get("silenced"):
        fake_process.proc.send_signal(signal.SIGUSR1)
    assert wait_for(lambda: fake_process.latest().get("v") == 0.0 and not fake_process.latest()["silenced"], 3.0)
    return fake_process


class Straight:
    """A controller that always asks for the same twist (the runner's safety is what is under test)."""

    limits = (0.33, 1.5)
    phase = Phase.DRIVING
    done = False

    def __init__(self, v: float) -> None:
        self.v = v

    def go(self) -> None:
        pass

    def step(self, obs):
        return Command(self.v, 0.0), Debug("STRAIGHT", Phase.DRIVING, 1)


def test_the_link_drives_the_fake_stretch_within_its_limits(domain, fake):
    link = make_link("dds", source="tf", domain_id=domain, graph_wait=5.0)
    try:
        assert link.cmd_ros_type == STRETCH_DRIVER.cmd_type
        assert wait_for(lambda: link.read().robot_age < 0.05)
        y0 = link.read().robot.y
        for _ in range(20):
            link.send(Command(0.3, 0.5))
            time.sleep(0.05)
        status = fake.latest()
        assert status["v"] == pytest.approx(0.3) and status["omega"] == pytest.approx(0.5)
        assert link.read().robot.y > y0 + 0.1  # the base moved forward (+y at the start) and mocap saw it
        link.send(Command(1.0, 3.0))
        assert wait_for(lambda: fake.latest()["v"] == pytest.approx(0.33))
        assert fake.latest()["omega"] == pytest.approx(1.5)
        assert link.health()["driver_mode"] == "navigation"
    finally:
        link.close()
    assert wait_for(lambda: fake.latest()["v"] == 0.0, 0.3)  # the final zero twist, well before the timeout


def test_silenced_poses_stop_the_robot_at_the_runners_next_tick(domain, fake):
    link = make_link("dds", source="tf", domain_id=domain, graph_wait=5.0)
    config = RunnerConfig(rate_hz=20.0, staleness=0.25, max_duration=2.5)
    runner = Runner(Straight(0.2), link, config)
    frames = []
    runner.subscribe(frames.append)
    silenced_at = []

    def silence_after_a_second():
        time.sleep(1.2)
        silenced_at.append(time.monotonic())
        fake.proc.send_signal(signal.SIGUSR1)

    try:
        assert wait_for(lambda: link.read().robot_age < 0.05)
        threading.Thread(target=silence_after_a_second, daemon=True).start()
        runner.run()
    finally:
        link.close()
    moving = [f for f in frames if f.command.v > 0.0]
    assert moving, "the robot never drove before the silence"
    stale = [f for f in frames if f.observation.robot_age > config.staleness]
    assert stale, "the pose stream never went stale"
    assert all(f.command.v == 0.0 and f.command.omega == 0.0 for f in stale)
    # The silence lasts to the end of the trial, so its stale poses are the trailing run of stale frames (a
    # loaded machine can also make the very first tick's pose stale, before the robot ever drove).
    first = len(frames)
    while first > 0 and frames[first - 1].observation.robot_age > config.staleness:
        first -= 1
    assert 0 < first < len(frames), "the silence left no stale frames at the end of the trial"
    prior = frames[first - 1]
    assert prior.command.v == pytest.approx(0.2)  # driving up to the tick that saw the stale pose, stopped at it
    # The base stopped because zero twists arrived, not because they stopped arriving.
    after = [s for s in fake.since(silenced_at[0] + config.staleness + 2 / config.rate_hz) if s["silenced"]]
    assert after and all(s["v"] == 0.0 for s in after)
    assert any(s["cmd_age"] is not None and s["cmd_age"] < 0.1 for s in after)


def test_a_killed_controller_process_stops_the_robot_by_the_driver_timeout(domain, fake):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    commander = subprocess.Popen(
        [sys.executable, "-m", "tests.controller.dds_commander", "--domain-id", str(domain), "--v", "0.2"],
        stdout=subprocess.PIPE,
        text=True,
        env=env,
        cwd=ROOT,
    )
    try:
        assert commander.stdout.readline().strip() == "commanding"
        assert wait_for(lambda: fake.latest().get("v") == pytest.approx(0.2), 10.0)
        killed = time.monotonic()
        commander.send_signal(signal.SIGKILL)
        commander.wait(timeout=5)
        assert wait_for(lambda: fake.latest()["v"] == 0.0 and fake.latest()["monotonic"] > killed, 3.0)
    finally:
        if commander.poll() is None:
            commander.kill()
            commander.wait()
    lines = fake.since(killed)
    stopped = next(s for s in lines if s["v"] == 0.0)
    still = [s for s in lines if s["monotonic"] < stopped["monotonic"]]
    # No zero twist came from a killed process: the base kept the last twist until the timeout ran out.
    assert still and all(s["v"] == pytest.approx(0.2) for s in still)
    elapsed = stopped["monotonic"] - killed
    assert STRETCH_DRIVER.timeout_s - 0.1 <= elapsed <= STRETCH_DRIVER.timeout_s + 0.25
