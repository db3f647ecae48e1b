"""Each request runs with its client's address in ``server.audit.REQUEST_CLIENT``, so every audit entry
it writes names where it came from (worker threads inherit the context)."""

from __future__ import annotations

from starlette.requests import HTTPConnection

from server.security.asgi import ScopedMiddleware


class ClientContextMiddleware(ScopedMiddleware):
    handles = ("http", "websocket")

    async def handle(self, scope, receive, send) -> None:
        from server.audit import REQUEST_CLIENT
        from server.routes.deps import client_address

        token = REQUEST_CLIENT.set(client_address(HTTPConnection(scope)))
        try:
            await self.app(scope, receive, send)
        finally:
            REQUEST_CLIENT.reset(token)
