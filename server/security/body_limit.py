"""A ceiling on request bodies: 413 before a byte is read when ``Content-Length`` is over it, and 413 as
soon as a chunked body passes it. No route of the server takes more than a questionnaire page or a note;
the default (``HALLWAY_MAX_BODY_BYTES``, 1 MiB) is far above that and far below what hurts the server.
"""

from __future__ import annotations

import json

from starlette.datastructures import Headers
from starlette.exceptions import HTTPException

from server.security.asgi import ScopedMiddleware


class BodyTooLargeError(HTTPException):
    """Raised from ``receive`` when a streamed body passes the limit (an HTTPException, so FastAPI keeps it)."""

    def __init__(self, limit: int) -> None:
        super().__init__(413, {"message": f"request body is larger than {limit} bytes", "limit": limit})


class BodyLimitMiddleware(ScopedMiddleware):
    def __init__(self, app, *, max_bytes: int) -> None:
        super().__init__(app)
        self.max_bytes = max_bytes

    async def handle(self, scope, receive, send) -> None:
        declared = Headers(scope=scope).get("content-length")
        if declared is not None:
            if not declared.isascii() or not declared.isdigit():
                await _reply(send, 400, {"message": "Content-Length is not a number"})
                return
            if int(declared) > self.max_bytes:
                await _reply(
                    send,
                    413,
                    {"message": f"request body is larger than {self.max_bytes} bytes", "limit": self.max_bytes},
                )
                return
        received = 0

        async def limited_receive():
            nonlocal received
            message = await receive()
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                if received > self.max_bytes:
                    raise BodyTooLargeError(self.max_bytes)
            return message

        started = False

        async def watched_send(message) -> None:
            nonlocal started
            started = started or message["type"] == "http.response.start"
            await send(message)

        try:
            await self.app(scope, limited_receive, watched_send)
        except BodyTooLargeError as error:  # raised where no route caught it (a middleware reading the body)
            if not started:
                await _reply(send, 413, error.detail)


async def _reply(send, status: int, detail: dict) -> None:
    body = json.dumps({"detail": detail}).encode()
    headers = [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode())]
    await send({"type": "http.response.start", "status": status, "headers": headers})
    await send({"type": "http.response.body", "body": body})
