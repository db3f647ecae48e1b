"""Route dependencies as ``Annotated`` aliases: the database session and who is calling.

``CurrentExperimenter`` admits a console session (cookie ``hallway_session``, or ``Authorization: Bearer``
for scripts); ``CurrentTablet`` admits a paired tablet (cookie ``hallway_tablet``) and carries the one
participant it may act for. No credentials: 401. The other kind of credential: 403, so a tablet can
never reach an experimenter route and the console never answers as a participant.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator
from contextlib import asynccontextmanager
from datetime import timedelta
from typing import Annotated, Any

from fastapi import Depends, HTTPException, status
from fastapi.responses import RedirectResponse
from sqlmodel import Session
from starlette.requests import HTTPConnection

from server.access import Principal, resolve_token
from server.robot.supervisor import ControllerSupervisor, ControllerUnavailableError
from server.runtime import Services
from server.settings import Settings

CONSOLE_COOKIE = "hallway_session"
TABLET_COOKIE = "hallway_tablet"
PHONE_COOKIE = "hallway_phone"


# These two are ``async`` only so that FastAPI runs them on the event loop instead of hopping to a worker
# thread for each: neither waits on anything. The session stays a plain generator: it is closed (its
# connection handed back) in a worker thread, never on the event loop.
async def get_services(connection: HTTPConnection) -> Services:
    return connection.app.state.services


ServicesDep = Annotated[Services, Depends(get_services)]


async def get_settings_dep(services: ServicesDep) -> Settings:
    return services.settings


SettingsDep = Annotated[Settings, Depends(get_settings_dep)]


def get_session(services: ServicesDep) -> Iterator[Session]:
    with services.session() as session:
        yield session


SessionDep = Annotated[Session, Depends(get_session)]


def _bearer(connection: HTTPConnection) -> str | None:
    header = connection.headers.get("authorization", "")
    scheme, _, value = header.partition(" ")
    return value.strip() if scheme.lower() == "bearer" and value else None


def identify(session: Session, connection: HTTPConnection) -> tuple[Principal | None, Principal | None]:
    """(console principal, tablet principal) from the request's credentials, either may be None."""
    bearer = _bearer(connection)
    idle = timedelta(minutes=connection.app.state.services.settings.session_idle_minutes)
    console = resolve_token(session, connection.cookies.get(CONSOLE_COOKIE) or bearer, "experimenter", idle=idle)
    tablet = resolve_token(session, connection.cookies.get(TABLET_COOKIE) or bearer, "tablet")
    return console, tablet


def _one_of(principals: tuple[Principal | None, Principal | None], want: int, wrong: str, missing: str) -> Principal:
    """The principal of the role asked for (0 = console, 1 = tablet): 403 naming the other role, else 401."""
    if principals[want] is not None:
        return principals[want]
    if principals[1 - want] is not None:
        raise HTTPException(status.HTTP_403_FORBIDDEN, {"message": wrong})
    raise HTTPException(status.HTTP_401_UNAUTHORIZED, {"message": missing}, headers={"WWW-Authenticate": "Bearer"})


def current_experimenter(connection: HTTPConnection, session: SessionDep) -> Principal:
    return _one_of(
        identify(session, connection), 0, "a participant tablet cannot do this", "log in to the console first"
    )


def current_tablet(connection: HTTPConnection, session: SessionDep) -> Principal:
    return _one_of(
        identify(session, connection),
        1,
        "only a paired participant tablet can do this",
        "this tablet is not paired; enter the code the experimenter shows",
    )


def current_phone(connection: HTTPConnection, session: SessionDep) -> Principal:
    """A paired distraction phone (cookie ``hallway_phone``): its own token, scoped to one participant."""
    from server.study.distraction.phone import resolve

    phone = resolve(session, connection.cookies.get(PHONE_COOKIE) or _bearer(connection))
    if phone is not None:
        return phone
    raise HTTPException(
        status.HTTP_401_UNAUTHORIZED,
        {"message": "this phone is not paired; enter the code the experimenter shows"},
        headers={"WWW-Authenticate": "Bearer"},
    )


CurrentExperimenter = Annotated[Principal, Depends(current_experimenter)]
CurrentTablet = Annotated[Principal, Depends(current_tablet)]
CurrentPhone = Annotated[Principal, Depends(current_phone)]


def client_address(connection: HTTPConnection) -> str:
    """The caller's address, for rate limits and the audit trail.

    ``X-Forwarded-For`` is believed only when the connection comes from one of ``HALLWAY_TRUSTED_PROXIES``
    (none by default): then the nearest address in it that is not itself a trusted proxy is the client.
    """
    peer = connection.client.host if connection.client else "unknown"
    trusted = set(connection.app.state.services.settings.trusted_proxies)
    if peer not in trusted:
        return peer
    hops = [hop.strip() for hop in ",".join(connection.headers.getlist("x-forwarded-for")).split(",") if hop.strip()]
    for hop in reversed(hops):
        if hop not in trusted:
            return hop[:64]
    return peer


async def get_supervisor(services: ServicesDep) -> ControllerSupervisor:
    """The controller-process supervisor; a server started without one answers 503 naming why."""
    if services.supervisor is None:
        raise ControllerUnavailableError("disabled", "this server runs without a controller process")
    return services.supervisor


SupervisorDep = Annotated[ControllerSupervisor, Depends(get_supervisor)]


def login_redirect(connection: HTTPConnection) -> RedirectResponse:
    """Where a console page sends a browser that is not logged in: the login page, then back here."""
    return RedirectResponse(f"/login?next={connection.url.path}", status_code=303)


class ServiceSlot:
    """One service an app makes on first use and keeps in ``services.extras[key]`` (e.g. the viewer hub),
    stopped when the app shuts down: pass :meth:`lifespan` to the router that owns it."""

    def __init__(self, key: str) -> None:
        self.key = key
        self._lock = threading.Lock()

    def get(self, services: Services, make: Callable[[], Any]) -> Any:
        with self._lock:
            service = services.extras.get(self.key)
            if service is None:
                service = services.extras[self.key] = make()
            return service

    @asynccontextmanager
    async def lifespan(self, app):
        yield
        service = app.state.services.extras.pop(self.key, None)
        if service is not None:
            service.stop()
