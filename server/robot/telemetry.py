"""Fan-out of live frames from the controller process to everyone who watches or records them.

``publish`` never blocks and never waits for a subscriber, so the control loop and the pipe reader are
never slowed by a slow consumer. Each subscriber chooses what it can afford:

- ``mode="all"`` (the recorder): every frame is queued without a bound; ``backlog`` tells how far behind
  the consumer is, so it can say so in an event and catch up. Nothing is dropped.
- ``mode="latest"`` (console websockets, the live 3D view): only the newest ``maxlen`` frames are kept;
  older ones are counted in ``dropped`` rather than delivered late.
"""

from __future__ import annotations

import asyncio
import threading
from collections import deque
from collections.abc import Callable
from typing import Any, Literal

Mode = Literal["all", "latest"]


class Subscription:
    """One consumer's queue on the bus. Safe to read from one thread while the bus publishes from another."""

    def __init__(self, bus: TelemetryBus, name: str, mode: Mode, maxlen: int) -> None:
        if mode not in ("all", "latest"):
            raise ValueError(f"mode must be 'all' or 'latest', got {mode!r}")
        if mode == "latest" and maxlen < 1:
            raise ValueError(f"maxlen must be >= 1 for mode 'latest', got {maxlen!r}")
        self.name = name
        self.mode = mode
        self._bus = bus
        self._items: deque[Any] = deque(maxlen=maxlen if mode == "latest" else None)
        self._ready = threading.Condition()
        self.delivered = 0
        self.dropped = 0
        self.closed = False

    @property
    def backlog(self) -> int:
        return len(self._items)

    def _put(self, item: Any) -> None:
        with self._ready:
            if self._items.maxlen is not None and len(self._items) == self._items.maxlen:
                self.dropped += 1
            self._items.append(item)
            self._ready.notify()

    def get(self, timeout: float | None = None) -> list[Any]:
        """Everything queued so far, waiting up to ``timeout`` seconds for at least one item."""
        with self._ready:
            if not self._items and not self.closed:
                self._ready.wait(timeout)
            items = list(self._items)
            self._items.clear()
        self.delivered += len(items)
        return items

    async def get_async(self, timeout: float = 0.1) -> list[Any]:
        """:meth:`get` for asyncio code, waiting in a worker thread so the event loop stays free."""
        return await asyncio.to_thread(self.get, timeout)

    def close(self) -> None:
        self._bus._remove(self)
        with self._ready:
            self.closed = True
            self._ready.notify_all()

    def __enter__(self) -> Subscription:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class TelemetryBus:
    """Publishes frames (or any items) to every current subscription."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._subscriptions: list[Subscription] = []
        self.published = 0

    def subscribe(self, name: str, *, mode: Mode = "latest", maxlen: int = 1) -> Subscription:
        subscription = Subscription(self, name, mode, maxlen)
        with self._lock:
            self._subscriptions = [*self._subscriptions, subscription]
        return subscription

    def publish(self, item: Any) -> None:
        subscriptions = self._subscriptions  # copy-on-write list: no lock held while delivering
        self.published += 1
        for subscription in subscriptions:
            subscription._put(item)

    def subscriptions(self) -> list[dict[str, Any]]:
        """Health of every consumer, for the console's status panel."""
        return [
            {"name": s.name, "mode": s.mode, "backlog": s.backlog, "delivered": s.delivered, "dropped": s.dropped}
            for s in self._subscriptions
        ]

    def _remove(self, subscription: Subscription) -> None:
        with self._lock:
            self._subscriptions = [s for s in self._subscriptions if s is not subscription]


class BusReader:
    """A daemon thread that hands what one bus subscription delivers to ``handle(items)`` until ``stop``.

    ``handle`` runs at least every ``poll_s`` seconds, with an empty list when nothing came, so it can
    do periodic work as well.
    """

    def __init__(self, handle: Callable[[list[Any]], None], *, thread_name: str, join_s: float, poll_s: float = 0.2):
        self._handle, self._thread_name, self._join_s, self._poll_s = handle, thread_name, join_s, poll_s
        self._stopping = threading.Event()
        self._subscription: Subscription | None = None
        self._thread: threading.Thread | None = None

    def start(self, bus: TelemetryBus, name: str, *, mode: Mode = "latest", maxlen: int = 1) -> None:
        self._subscription = bus.subscribe(name, mode=mode, maxlen=maxlen)
        self._thread = threading.Thread(target=self._run, name=self._thread_name, daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stopping.set()
        if self._subscription is not None:
            self._subscription.close()
        if self._thread is not None:
            self._thread.join(timeout=self._join_s)

    def _run(self) -> None:
        while not self._stopping.is_set():
            self._handle(self._subscription.get(timeout=self._poll_s))
