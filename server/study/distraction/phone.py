"""The participant's distraction phone: paired with a 6-digit code like the tablet, with a token of its
own that names one participant and reaches only the phone's routes (role ``distraction phone``).

Codes and tokens are kept as SHA-256 digests (``server.access.digest``), exactly as tablet ones are; the
phone's rows live in tables of their own so a phone code can never pair a tablet, nor the reverse.
"""

from __future__ import annotations

from datetime import datetime, timedelta

from sqlmodel import Session, select

from db.models import DistractionPhone, DistractionPhoneCode, SoundCheck, utcnow
from server.access import Principal, digest, issue_code, redeem_code, token_row
from server.audit import audit
from server.errors import InvalidInputError, found

ROLE = "distraction phone"
KIND = "phone"
PAIRING_DIGITS = 6
SOUND_CHECK_SHARE = 0.9
"""Share of the check phrase that must have played before "I heard it" counts."""
_TOUCH_EVERY = timedelta(seconds=30)


def _aware(moment: datetime) -> datetime:
    return moment if moment.tzinfo is not None else moment.replace(tzinfo=utcnow().tzinfo)


def actor_of(phone: DistractionPhone) -> str:
    return f"phone:{phone.id}"


def create_code(session: Session, *, participant_id: int, actor: str, minutes: float) -> tuple[str, datetime]:
    """A fresh code for the participant's phone; earlier unused phone codes for them stop working."""
    return issue_code(
        session, DistractionPhoneCode, participant_id=participant_id, actor=actor, minutes=minutes, role=ROLE
    )


def pair(session: Session, *, code: str, label: str, hours: float) -> tuple[str, DistractionPhone]:
    """Exchange a live phone code for a phone token; earlier phones of the participant are unpaired.

    Raises:
        PairingRejectedError: wrong, used or expired code.
    """
    now = utcnow()
    row = redeem_code(session, DistractionPhoneCode, code, now)
    for old in live_phones(session, row.participant_id):
        old.revoked_at = now
        session.add(old)
    raw, phone = token_row(
        DistractionPhone, hours=hours, now=now, participant_id=row.participant_id, label=(label or "phone")[:120]
    )
    session.add(phone)
    session.flush()
    audit(session, actor=actor_of(phone), action="pair", entity="participant", entity_id=row.participant_id, role=ROLE)
    session.commit()
    return raw, phone


def resolve(session: Session, raw: str | None) -> Principal | None:
    """The phone behind a token if it is live, as a principal of kind ``phone``; else None."""
    if not raw or len(raw) > 200:
        return None
    phone = session.exec(select(DistractionPhone).where(DistractionPhone.token_sha256 == digest(raw))).first()
    now = utcnow()
    if phone is None or phone.revoked_at is not None or _aware(phone.expires_at) <= now:
        return None
    if now - _aware(phone.last_seen_at) > _TOUCH_EVERY:
        phone.last_seen_at = now
        session.add(phone)
        session.commit()
    return Principal(phone.id, KIND, actor_of(phone), None, phone.participant_id)


def live_phones(session: Session, participant_id: int) -> list[DistractionPhone]:
    now = utcnow()
    rows = session.exec(
        select(DistractionPhone).where(
            DistractionPhone.participant_id == participant_id, DistractionPhone.revoked_at.is_(None)
        )
    )
    return [row for row in rows if _aware(row.expires_at) > now]


def unpair(session: Session, *, phone_id: int, actor: str) -> None:
    phone = found(session.get(DistractionPhone, phone_id), "distraction phone", phone_id)
    if phone.revoked_at is None:
        phone.revoked_at = utcnow()
        session.add(phone)
        audit(session, actor=actor, action="revoke", entity="distraction_phone", entity_id=phone_id)
        session.commit()


def record_sound_check(
    session: Session,
    *,
    participant_id: int,
    phone_id: int | None,
    heard: bool,
    played_s: float,
    phrase_s: float,
    gain: float,
    simulated: bool = False,
) -> SoundCheck:
    """Store one sound check; it passes when the participant heard it and most of the phrase played."""
    if not isinstance(played_s, int | float) or not 0.0 <= played_s <= 600.0:
        raise InvalidInputError("played_s", f"{played_s!r} is not allowed", "0-600 seconds")
    check = SoundCheck(
        participant_id=participant_id,
        phone_id=phone_id,
        heard=bool(heard) and played_s >= SOUND_CHECK_SHARE * phrase_s,
        played_s=round(float(played_s), 3),
        gain=gain,
        simulated=simulated,
    )
    session.add(check)
    session.flush()
    audit(
        session,
        actor=f"phone:{phone_id}" if phone_id else "simulated-phone",
        action="sound_check",
        entity="participant",
        entity_id=participant_id,
        passed=check.heard,
    )
    session.commit()
    return check


def passed_sound_check(session: Session, participant_id: int, phone_ids: list[int] | None = None) -> SoundCheck | None:
    """The latest sound check if it passed (on one of ``phone_ids`` when given), else None."""
    query = select(SoundCheck).where(SoundCheck.participant_id == participant_id)
    latest = session.exec(query.order_by(SoundCheck.id.desc())).first()
    if latest is None or not latest.heard:
        return None
    if phone_ids is not None and latest.phone_id not in phone_ids and not latest.simulated:
        return None
    return latest
