"""The shape every pure ASGI middleware of the server shares: act on some connection types, pass the rest.

A subclass names the scope types it acts on in ``handles`` and implements ``handle``; lifespan and the
types it does not name go to the wrapped app untouched.
"""

from __future__ import annotations

from abc import ABC, abstractmethod


class ScopedMiddleware(ABC):
    handles: tuple[str, ...] = ("http",)

    def __init__(self, app) -> None:
        self.app = app

    async def __call__(self, scope, receive, send) -> None:
        if scope["type"] not in self.handles:
            await self.app(scope, receive, send)
            return
        await self.handle(scope, receive, send)

    @abstractmethod
    async def handle(self, scope, receive, send) -> None:
        """Serve one connection of a type named in ``handles``."""
