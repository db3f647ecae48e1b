"""``Server-Timing`` on every HTTP response: how long the server itself took, in milliseconds.

A slow answer on a tablet is then either the server (this figure is large) or the network, the client or
the machine's scheduling (this figure is small); browsers show it in their network panel and the
benchmark reads it.
"""

from __future__ import annotations

import time

from server.security.asgi import ScopedMiddleware


class ServerTimingMiddleware(ScopedMiddleware):
    """Pure ASGI middleware: time from the request arriving to the response headers leaving."""

    async def handle(self, scope, receive, send) -> None:
        started = time.perf_counter()

        async def send_timed(message) -> None:
            if message["type"] == "http.response.start":
                took = (time.perf_counter() - started) * 1e3
                headers = [*message.get("headers", ()), (b"server-timing", f"app;dur={took:.2f}".encode())]
                message = {**message, "headers": headers}
            await send(message)

        await self.app(scope, receive, send_timed)


def server_ms(headers) -> float | None:
    """The ``app`` duration from a response's ``Server-Timing`` header, or None without one."""
    for part in (headers.get("server-timing") or "").split(","):
        name, _, params = part.strip().partition(";")
        if name == "app" and params.startswith("dur="):
            return float(params[4:])
    return None
