"""Live telemetry to the browsers: console websockets (frames, status, events) and tablet websockets.

One pump thread reads the bus (``mode="latest"``, so it can never hold the loop or the recorder back),
turns the newest frame into one compact JSON text and hands it to the event loop. Every websocket
client has its own slot holding only the newest frame plus a short queue of events, and its own sender
task throttled to the client's rate: a slow client skips frames, it never delays the others. Events
(go, ready, e-stop, trial end) are never throttled away, so the gong sounds on every console and on
the participant's tablet.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import logging
import threading
import time
from collections import deque
from typing import Any

from controller import jsonable
from server.robot.telemetry import BusReader

log = logging.getLogger("hallway.live")
EVENT_KINDS = frozenset(
    {"ready", "go", "estop", "estop_reset", "trial_end", "traversal_start", "traversal_end", "mission_done",
     "input_fault", "inputs_ok", "controller_error", "link_error", "separation_guard", "contact", "stop_requested"}
)  # fmt: skip
TABLET_EVENTS = frozenset({"go"})


def frame_summary(item) -> dict[str, Any]:
    """The part of a frame the console shows: poses, command, timing and the controller's intent."""
    frame = item.frame
    obs, debug = frame.observation, frame.debug
    robot = obs.robot
    summary: dict[str, Any] = {
        "type": "frame",
        "trial_id": item.trial_id,
        "participant_id": getattr(item, "participant_id", None),
        "emitted_at": getattr(item, "emitted_at", 0.0),
        "tick": frame.tick,
        "t": frame.t,
        "latency_ms": frame.latency_ms,
        "robot": {"x": robot.x, "y": robot.y, "yaw": robot.yaw, "v": robot.v, "omega": robot.omega},
        "robot_age": obs.robot_age,
        "humans": [
            {"id": h.id, "x": h.x, "y": h.y, "yaw": h.yaw, "vx": h.vx, "vy": h.vy, "age": h.age} for h in obs.humans
        ],
        "command": {"v": frame.command.v, "omega": frame.command.omega},
        "debug": None,
    }
    if debug is not None:
        names = list(debug.intent_names)
        summary["debug"] = {
            "strategy": debug.strategy,
            "phase": str(debug.phase),
            "traversal": debug.traversal,
            "intent": names[debug.g_star] if debug.g_star is not None and debug.g_star < len(names) else None,
            "intent_names": names,
            "belief": debug.belief,
            "passing_side": debug.passing_side,
            "lane": debug.lane,
            "solve_ms": debug.solve_ms,
        }
    return jsonable(summary)


class _Client:
    def __init__(self, websocket, *, hz: float, participant_id: int | None = None) -> None:
        self.websocket = websocket
        self.period = 1.0 / hz if hz > 0 else 0.0
        self.participant_id = participant_id
        self.frame: str | None = None
        self.events: deque[str] = deque(maxlen=256)
        self.wake = asyncio.Event()
        self.loop = asyncio.get_running_loop()
        self.sent = 0
        self.skipped = 0
        self.last_sent = 0.0

    def offer_frame(self, text: str) -> None:
        if self.frame is not None:
            self.skipped += 1
        self.frame = text
        self.wake.set()

    def offer_event(self, text: str) -> None:
        self.events.append(text)
        self.wake.set()


class LiveHub:
    """Fan-out from the bus and the supervisor to websocket clients; see the module docstring."""

    def __init__(self, services) -> None:
        self.services = services
        self.consoles: set[_Client] = set()
        self.tablets: set[_Client] = set()
        self._reader = BusReader(self._take, thread_name="live-hub", join_s=2.0)
        self._last_status = 0.0
        self._status_dirty = threading.Event()
        self._clients_lock = threading.Lock()

    def start(self) -> None:
        self._reader.start(self.services.bus, "console", mode="latest", maxlen=512)

    def stop(self) -> None:
        self._reader.stop()

    # ------------------------------------------------------------------ from any thread
    def status_changed(self) -> None:
        self._status_dirty.set()

    def participant_changed(self, participant_id: int) -> None:
        """Tell that participant's tablets (and the consoles) that their protocol state changed."""
        text = json.dumps({"type": "state", "participant_id": participant_id})
        self._call(self._dispatch_state, participant_id, text)

    def _call(self, fn, *args) -> None:
        """Run ``fn`` on every event loop that has clients (one under uvicorn; tests may run several)."""
        with self._clients_lock:
            loops = {client.loop for client in (*self.consoles, *self.tablets)}
        for loop in loops:
            if not loop.is_closed():
                with contextlib.suppress(RuntimeError):  # the loop closed between the check and the call
                    loop.call_soon_threadsafe(fn, *args)

    def _status_text(self) -> str:
        supervisor = self.services.supervisor
        status = supervisor.status() if supervisor is not None else {"process": "disabled"}
        recorder = self.services.recorder
        if recorder is not None:
            status["recorder"] = {k: recorder.status().get(k) for k in ("backlog", "pending", "errors", "running")}
        return json.dumps(jsonable({"type": "status", "status": status}))

    def _take(self, items: list) -> None:
        now = time.monotonic()
        if self._status_dirty.is_set() or now - self._last_status > 1.0:
            self._status_dirty.clear()
            self._last_status = now
            if self.consoles:
                self._call(self._dispatch_status, self._status_text())
        frames = [item for item in items if hasattr(item, "frame")]
        if not frames or not (self.consoles or self.tablets):
            return
        events = [(item, event) for item in frames for event in item.frame.events if event.kind in EVENT_KINDS]
        try:
            text = json.dumps(frame_summary(frames[-1]), allow_nan=False)
        except (TypeError, ValueError):
            log.exception("live: frame not serialisable")
            return
        event_texts = [
            (
                getattr(item, "participant_id", None),
                event.kind,
                json.dumps(
                    jsonable(
                        {
                            "type": "event",
                            "trial_id": item.trial_id,
                            "kind": event.kind,
                            "t": event.t,
                            "payload": event.payload,
                        }
                    )
                ),
            )
            for item, event in events
        ]
        self._call(self._dispatch_frame, text, event_texts)

    # ------------------------------------------------------------------ on the event loop
    def _here(self, clients: set[_Client]) -> list[_Client]:
        loop = asyncio.get_running_loop()
        with self._clients_lock:
            return [client for client in clients if client.loop is loop]

    def _dispatch_frame(self, text: str, events: list[tuple[int | None, str, str]]) -> None:
        for client in self._here(self.consoles):
            for _, _, event in events:
                client.offer_event(event)
            client.offer_frame(text)
        for participant_id, kind, event in events:
            if kind in TABLET_EVENTS:
                for client in self._here(self.tablets):
                    if client.participant_id == participant_id:
                        client.offer_event(event)

    def _dispatch_status(self, text: str) -> None:
        for client in self._here(self.consoles):
            client.offer_event(text)

    def _dispatch_state(self, participant_id: int, text: str) -> None:
        for client in self._here(self.consoles):
            client.offer_event(text)
        for client in self._here(self.tablets):
            if client.participant_id == participant_id:
                client.offer_event(text)

    async def serve(self, websocket, *, hz: float, participant_id: int | None = None, tablet: bool = False) -> None:
        """Run one client until it disconnects: send what arrives, read only to notice the close."""
        client = _Client(websocket, hz=hz, participant_id=participant_id)
        group = self.tablets if tablet else self.consoles
        with self._clients_lock:
            group.add(client)
        if not tablet:
            client.offer_event(self._status_text())
        reader = asyncio.create_task(self._drain_incoming(websocket))
        try:
            while not reader.done():
                waiter = asyncio.create_task(client.wake.wait())
                done, _ = await asyncio.wait({waiter, reader}, return_when=asyncio.FIRST_COMPLETED)
                if reader in done:
                    waiter.cancel()
                    break
                client.wake.clear()
                while client.events:
                    await websocket.send_text(client.events.popleft())
                if client.frame is not None:
                    # Throttle by the time since the last frame sent, not by sleeping after each send:
                    # a frame that arrives on schedule goes out at once instead of waiting a period.
                    early = 0.8 * client.period - (time.monotonic() - client.last_sent)
                    if early > 0:
                        await asyncio.sleep(early)
                    text, client.frame = client.frame, None
                    if text is None:
                        continue
                    await websocket.send_text(text)
                    client.last_sent = time.monotonic()
                    client.sent += 1
        except Exception:  # noqa: BLE001 - a client going away mid-send is normal
            pass
        finally:
            with self._clients_lock:
                group.discard(client)
            reader.cancel()

    @staticmethod
    async def _drain_incoming(websocket) -> None:
        with contextlib.suppress(Exception):
            while True:
                await websocket.receive_text()
