"""The participant tablet's API: pair with a code, then read and answer only its participant's current step.

No route here takes a participant id: the tablet token names the participant, so a tablet cannot
address anyone else's data. Answers are validated per page (422 naming each item) and never logged.
"""

from __future__ import annotations

from fastapi import APIRouter, Request, Response, WebSocket, status

from server import access
from server.ratelimit import client_key
from server.routes.auth import set_session_cookie
from server.routes.deps import TABLET_COOKIE, CurrentTablet, ServicesDep, SessionDep, client_address
from server.routes.live_sockets import serve_live
from server.schemas import ConsentIn, PageIn, PairedPublic, PairIn, SubmitIn, TabletState
from server.study import complete_step, record_consent, views
from server.study.participants import get_participant

router = APIRouter(prefix="/api/tablet", tags=["tablet"])


@router.post("/pair", response_model=PairedPublic)
def pair(
    body: PairIn, request: Request, response: Response, session: SessionDep, services: ServicesDep
) -> PairedPublic:
    """Enter the code shown on the console; failures are rate-limited per tablet, with back-off (429)."""
    client = client_key(client_address(request))
    services.pairing_limiter.check(client)
    try:
        raw, participant_id = access.pair_tablet(
            session, code=body.code, label=body.label, hours=services.settings.tablet_hours
        )
    except access.PairingRejectedError:
        services.pairing_limiter.failed(client)
        raise
    set_session_cookie(response, services, raw, name=TABLET_COOKIE, hours=services.settings.tablet_hours)
    services.participant_changed(participant_id)
    return PairedPublic(participant_code=get_participant(session, participant_id).code)


@router.post("/unpair", status_code=status.HTTP_204_NO_CONTENT)
def unpair(who: CurrentTablet, session: SessionDep, response: Response) -> None:
    access.revoke_token(session, token_id=who.token_id, actor=who.actor)
    response.delete_cookie(TABLET_COOKIE, path="/")


def _state_after_change(who, session, services) -> TabletState:
    """The tablet's new state, read before the consoles and sockets hear of the change (an ended
    session's socket is closed with the unpairing)."""
    shown = views.tablet_state(session, who.participant_id, actor=who.actor)
    services.participant_changed(who.participant_id)
    return shown


@router.get("/state", response_model=TabletState)
def state(who: CurrentTablet, session: SessionDep) -> TabletState:
    """The participant's current step as the tablet shows it, with answers already saved."""
    return views.tablet_state(session, who.participant_id, actor=who.actor)


@router.post("/consent", response_model=TabletState)
def consent(body: ConsentIn, who: CurrentTablet, session: SessionDep, services: ServicesDep) -> TabletState:
    """Agree (with the form's opt-ins) or decline the consent form that was shown (version and hash)."""
    record_consent(session, who.participant_id, body.model_dump(), actor=who.actor)
    return _state_after_change(who, session, services)


@router.post("/steps/{step}/complete", response_model=TabletState)
def complete(step: str, who: CurrentTablet, session: SessionDep, services: ServicesDep) -> TabletState:
    """The participant read the instructions or the debrief."""
    complete_step(session, who.participant_id, step, actor=who.actor)
    return _state_after_change(who, session, services)


@router.put("/questionnaires/{step}/pages/{instrument}")
def save_page(
    step: str, instrument: str, body: PageIn, who: CurrentTablet, session: SessionDep, services: ServicesDep
) -> dict:
    """Save one page (one instrument) of the current questionnaire; missing required answers are a 422."""
    saved = views.save_page(session, who.participant_id, step=step, instrument=instrument, answers=body.answers)
    services.participant_changed(who.participant_id)  # the consoles show which page the participant is on
    return {"step": step, "instrument": instrument, "saved": saved}


@router.post("/questionnaires/{step}", response_model=TabletState)
def submit(step: str, body: SubmitIn, who: CurrentTablet, session: SessionDep, services: ServicesDep) -> TabletState:
    """Submit the questionnaire step from its saved pages; the tablet then shows the next step."""
    views.submit_step(session, who.participant_id, step=step, extra=body.answers, actor=who.actor)
    return _state_after_change(who, session, services)


@router.websocket("/live")
async def live(websocket: WebSocket) -> None:
    """``{"type": "state"}`` when the participant's step changes, ``{"type": "event", "kind": "go"}``."""
    await serve_live(websocket, "tablet", hz=0)
