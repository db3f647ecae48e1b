"""The 3D view in the console: viser proxied under ``/viewer/``, and trial exports for co-authors.

- ``GET /viewer/{view}/`` and the websocket ``/viewer/{view}``: viser's client and scene stream for
  ``live``, ``trial/<id>`` or ``compare/<a>/<b>``, only for a console session (the websocket also
  only from this server's own pages).
The trial's standalone ``.viser`` and HTML replays are downloads like any other (``server.routes.exports``).

The hub (one viser server on loopback) starts with the first request that needs it and stops with
the app; it lives in ``services.extras["viewer"]``.
"""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Request, WebSocket
from fastapi.responses import Response
from starlette.concurrency import run_in_threadpool
from starlette.requests import HTTPConnection

from db.models import Trial
from server.routes.deps import CurrentExperimenter, ServicesDep, ServiceSlot, identify
from server.schemas import DbId
from server.viewer import RecordedTrial, TrialInfo, ViewerHub, ViewerProxy, load_trial

KEY = "viewer"
_HUB = ServiceSlot(KEY)


def _same_origin(connection: HTTPConnection) -> bool:
    origin = connection.headers.get("origin")
    return origin is None or origin.split("://", 1)[-1] == connection.headers.get("host", "")


def _live_info(services, trial_id: Any) -> TrialInfo:
    if trial_id is None:
        return TrialInfo.from_config({})
    with services.session() as session:
        trial = session.get(Trial, trial_id)
        return TrialInfo.from_config(trial.controller_config if trial else {})


def viewer_hub(services) -> ViewerHub:
    """The server's viewer hub, started on first use."""

    def make() -> ViewerHub:
        def loader(trial_id: DbId) -> RecordedTrial:
            with services.session() as session:
                return load_trial(session, trial_id)

        supervisor = services.supervisor
        return ViewerHub(
            loader,
            bus=services.bus,
            live_info=lambda trial_id: _live_info(services, trial_id),
            link_status=(lambda: supervisor.status()) if supervisor is not None else None,
        ).start()

    return _HUB.get(services, make)


router = APIRouter(tags=["viewer"], lifespan=_HUB.lifespan)


def _proxy(services) -> ViewerProxy:
    def authorize(connection: HTTPConnection) -> bool:
        if connection.scope["type"] == "websocket" and not _same_origin(connection):
            return False
        with services.session() as session:
            console, _tablet = identify(session, connection)
        return console is not None

    return ViewerProxy(
        lambda: f"127.0.0.1:{viewer_hub(services).port}", authorize, secret=lambda: viewer_hub(services).proxy_secret
    )


@router.get("/viewer/{path:path}", include_in_schema=False)
async def viewer_page(request: Request, path: str) -> Response:
    """viser's client page for a view (the experimenter session is checked by the proxy)."""
    return await _proxy(request.app.state.services).http(request, path)


@router.websocket("/viewer/{path:path}")
async def viewer_socket(websocket: WebSocket, path: str) -> None:
    """The scene stream of a view, bridged to viser with its subprotocol (closed when the session ends)."""
    services = websocket.app.state.services

    def lookup():
        with services.session() as session:
            return identify(session, websocket)[0]

    console = await run_in_threadpool(lookup)
    if console is None:
        await websocket.close(code=1008)
        return
    with services.sockets.track(console.token_id, websocket):
        await _proxy(services).websocket(websocket, path)


@router.get("/api/viewer/status")
def viewer_status(_: CurrentExperimenter, services: ServicesDep) -> dict[str, Any]:
    """How many browsers watch which view (the hub starts on first use, so it may not be running)."""
    hub = services.extras.get(KEY)
    if hub is None:
        return {"running": False, "sessions": []}
    return {"running": True, "sessions": [type(s).__name__ for s in list(hub.sessions.values())]}
