"""Access control as keyword-only service functions: accounts, console sessions, tablet pairing, revocation.

Only digests of secrets reach the database (argon2 for passwords, SHA-256 for random tokens and pairing
codes). A console session and a paired tablet are both ``AccessToken`` rows; a tablet's row names the one
participant it may act for, which is how every tablet route is scoped. Every change is audited, with
identifiers only.
"""

from __future__ import annotations

import hashlib
import re
import secrets
from dataclasses import dataclass
from datetime import datetime, timedelta

from argon2 import PasswordHasher
from argon2.exceptions import InvalidHashError, VerificationError
from sqlalchemy import event
from sqlmodel import Session, select

from db.models import (
    USERNAME_PATTERN,
    AccessToken,
    Experimenter,
    PairingCode,
    Participant,
    TabletPublic,
    TabletsPublic,
    utcnow,
)
from server.audit import audit
from server.errors import AlreadyExistsError, InvalidInputError, NotFoundError, StudyToolError, found

PAIRING_DIGITS = 6
MIN_PASSWORD = 8
_TOUCH_EVERY = timedelta(seconds=60)
_hasher = PasswordHasher()
_USERNAME = re.compile(USERNAME_PATTERN)
# Verified against when the user does not exist, so a wrong name costs as long as a wrong password.
_DUMMY_HASH = _hasher.hash(secrets.token_hex(16))


class PairingRejectedError(StudyToolError):
    """The pairing code is wrong, used or expired (one message for all, so it tells an attacker nothing)."""

    status_code = 403

    def __init__(self) -> None:
        super().__init__("this pairing code is not valid; ask the experimenter for a new one")


def digest(secret: str) -> str:
    """SHA-256 hex of a random token or code (random secrets need no slow hash)."""
    return hashlib.sha256(secret.encode("utf-8")).hexdigest()


def new_token() -> str:
    return secrets.token_urlsafe(32)


def token_row(model, *, hours: float, now: datetime | None = None, **fields):
    """A fresh raw token and a new, unsaved ``model`` row that holds only its digest, live for ``hours``
    from ``now``; returns (raw token, row)."""
    raw = new_token()
    now = now or utcnow()
    row = model(
        token_sha256=digest(raw), created_at=now, last_seen_at=now, expires_at=now + timedelta(hours=hours), **fields
    )
    return raw, row


def _aware(moment: datetime) -> datetime:
    """SQLite hands timestamps back without a zone; they were written as UTC."""
    return moment if moment.tzinfo is not None else moment.replace(tzinfo=utcnow().tzinfo)


def _live_code(session: Session, model, code: str, now: datetime):
    rows = session.exec(select(model).where(model.code_sha256 == digest(code), model.used_at.is_(None)))
    return next((row for row in rows if _aware(row.expires_at) > now), None)


def fresh_code(session: Session, model, participant_id: int, now: datetime) -> str:
    """A new pairing code of ``model`` (tablet or phone codes) for the participant; their earlier unused
    codes of that kind stop working. Only the code's digest is stored, by the caller."""
    for old in session.exec(select(model).where(model.participant_id == participant_id, model.used_at.is_(None))):
        old.expires_at = min(_aware(old.expires_at), now)
        session.add(old)
    while True:
        code = f"{secrets.randbelow(10**PAIRING_DIGITS):0{PAIRING_DIGITS}d}"
        if _live_code(session, model, code, now) is None:
            return code


def issue_code(
    session: Session, model, *, participant_id: int, actor: str, minutes: float, **detail
) -> tuple[str, datetime]:
    """A fresh code of ``model`` (tablet or phone codes) for an enrolled participant, valid for ``minutes``;
    audited as ``pairing_code`` with ``detail`` and committed. Returns (code, expiry)."""
    if session.get(Participant, participant_id) is None:
        raise NotFoundError("participant", participant_id)
    now = utcnow()
    code = fresh_code(session, model, participant_id, now)
    expires = now + timedelta(minutes=minutes)
    session.add(
        model(
            participant_id=participant_id,
            code_sha256=digest(code),
            created_by=actor[:64],
            created_at=now,
            expires_at=expires,
        )
    )
    session.flush()
    audit(session, actor=actor, action="pairing_code", entity="participant", entity_id=participant_id, **detail)
    session.commit()
    return code, expires


def redeem_code(session: Session, model, code: str, now: datetime):
    """The live code row of ``model`` that ``code`` (ASCII digits, spaces ignored) names, marked used.

    Raises:
        PairingRejectedError: wrong, used or expired code.
    """
    code = (code or "").strip().replace(" ", "")
    if not re.fullmatch(rf"[0-9]{{{PAIRING_DIGITS}}}", code):
        raise PairingRejectedError()
    row = _live_code(session, model, code, now)
    if row is None:
        raise PairingRejectedError()
    row.used_at = now
    session.add(row)
    return row


# Experimenter accounts --------------------------------------------------------------------------------


def add_experimenter(session: Session, *, username: str, password: str, actor: str) -> Experimenter:
    """Create an account with an argon2 password hash.

    Raises:
        InvalidInputError: the name is not 2-32 lower-case letters/digits/``_.-``, or the password is short.
        AlreadyExistsError: the name is taken.
    """
    if not _USERNAME.fullmatch(username or ""):
        raise InvalidInputError(
            "username", f"{username!r} is not allowed", "2-32 characters: a-z first, then a-z 0-9 _ . -"
        )
    if len(password or "") < MIN_PASSWORD:
        raise InvalidInputError("password", f"must have at least {MIN_PASSWORD} characters")
    if session.exec(select(Experimenter).where(Experimenter.username == username)).first():
        raise AlreadyExistsError("experimenter", username)
    user = Experimenter(username=username, password_hash=_hasher.hash(password))
    session.add(user)
    session.flush()
    audit(session, actor=actor, action="user_add", entity="experimenter", entity_id=user.id, username=username)
    session.commit()
    return user


def set_password(session: Session, *, username: str, password: str, actor: str) -> Experimenter:
    """Replace a password; the account's open console sessions are revoked."""
    user = _user(session, username)
    if len(password or "") < MIN_PASSWORD:
        raise InvalidInputError("password", f"must have at least {MIN_PASSWORD} characters")
    user.password_hash = _hasher.hash(password)
    session.add(user)
    _revoke_where(session, AccessToken.experimenter_id == user.id)
    audit(session, actor=actor, action="user_password", entity="experimenter", entity_id=user.id)
    session.commit()
    return user


def disable_experimenter(session: Session, *, username: str, actor: str) -> Experimenter:
    """Disable an account (kept for the audit trail) and end its sessions."""
    user = _user(session, username)
    user.disabled = True
    session.add(user)
    _revoke_where(session, AccessToken.experimenter_id == user.id)
    audit(session, actor=actor, action="user_disable", entity="experimenter", entity_id=user.id)
    session.commit()
    return user


def startup_account(session: Session, *, username: str, password: str | None) -> Experimenter:
    """The account a start-up link is used as: an existing, enabled one, or a new one made with ``password``.

    Raises:
        InvalidInputError: a new name without a valid password, or a disabled account.
    """
    user = session.exec(select(Experimenter).where(Experimenter.username == username)).first()
    if user is not None:
        if user.disabled:
            raise InvalidInputError("username", f"the account {username!r} is disabled")
        return user
    if not password:
        raise InvalidInputError("password", f"{username!r} is a new account: choose a password for it")
    return add_experimenter(session, username=username, password=password, actor="start-up token")


def list_experimenters(session: Session) -> list[Experimenter]:
    return list(session.exec(select(Experimenter).order_by(Experimenter.username)))


def _user(session: Session, username: str) -> Experimenter:
    query = select(Experimenter).where(Experimenter.username == username)
    return found(session.exec(query).first(), "experimenter", username)


def check_password(session: Session, *, username: str, password: str) -> Experimenter | None:
    """The enabled account if the password matches, else None (same cost whether or not the name exists)."""
    user = session.exec(select(Experimenter).where(Experimenter.username == username)).first()
    try:
        _hasher.verify(user.password_hash if user else _DUMMY_HASH, password)
    except (VerificationError, InvalidHashError):
        return None
    if user is None or user.disabled:
        return None
    if _hasher.check_needs_rehash(user.password_hash):
        user.password_hash = _hasher.hash(password)
        session.add(user)
        session.commit()
    return user


def record_failed_login(session: Session, *, username: str | None, how: str) -> None:
    """Audit a refused login with the client's address; the name only if it is an account (a password
    typed into the name field must not end up in the trail)."""
    known = bool(username) and session.exec(select(Experimenter.id).where(Experimenter.username == username)).first()
    audit(
        session,
        actor="anonymous",
        action="login_failed",
        entity="experimenter",
        how=how,
        username=username if known else None,
        account_known=bool(known),
    )
    session.commit()


# Tokens -----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Principal:
    """Who is calling: an experimenter's console session or a tablet paired to one participant."""

    token_id: int
    kind: str
    actor: str
    experimenter_id: int | None = None
    participant_id: int | None = None


def open_console_session(session: Session, *, experimenter: Experimenter | None, hours: float, how: str) -> str:
    """A new console session token (the cookie value); ``experimenter`` is None for the start-up token."""
    raw, row = token_row(
        AccessToken,
        hours=hours,
        kind="experimenter",
        experimenter_id=experimenter.id if experimenter else None,
        label=experimenter.username if experimenter else "start-up token",
    )
    session.add(row)
    session.flush()
    audit(session, actor=_actor(row), action="login", entity="access_token", entity_id=row.id, how=how)
    session.commit()
    return raw


def _actor(row: AccessToken) -> str:
    if row.kind == "tablet":
        return f"tablet:{row.id}"
    return f"experimenter:{row.label}" if row.experimenter_id else "console-token"


def resolve_token(session: Session, raw: str | None, kind: str, *, idle: timedelta | None = None) -> Principal | None:
    """The principal behind a token of ``kind`` if it is live (not revoked, not expired, and used within
    ``idle`` when given: the activity stamp is kept to the minute), else None."""
    if not raw or len(raw) > 200:
        return None
    row = session.exec(select(AccessToken).where(AccessToken.token_sha256 == digest(raw))).first()
    now = utcnow()
    if row is None or row.kind != kind or row.revoked_at is not None or _aware(row.expires_at) <= now:
        return None
    if idle is not None and now - _aware(row.last_seen_at) > idle + _TOUCH_EVERY:
        return None
    if now - _aware(row.last_seen_at) > _TOUCH_EVERY:
        row.last_seen_at = now
        session.add(row)
        session.commit()
    return Principal(row.id, row.kind, _actor(row), row.experimenter_id, row.participant_id)


def revoke_token(session: Session, *, token_id: int, actor: str) -> None:
    """End one session or unpair one tablet (idempotent)."""
    row = found(session.get(AccessToken, token_id), "access token", token_id)
    if row.revoked_at is None:
        row.revoked_at = utcnow()
        session.add(row)
        _announce_revoked(session, [row.id])
        audit(session, actor=actor, action="revoke", entity="access_token", entity_id=row.id, kind=row.kind)
        session.commit()


def _revoke_where(session: Session, condition) -> int:
    rows = list(session.exec(select(AccessToken).where(condition, AccessToken.revoked_at.is_(None))))
    for row in rows:
        row.revoked_at = utcnow()
        session.add(row)
    _announce_revoked(session, [row.id for row in rows])
    return len(rows)


# Revocations reach the open websockets once the transaction that made them commits: the server's sessions
# carry ``info["on_revoke"]`` (``server.runtime.Services.session``); a CLI session has none and needs none.
REVOKED_KEY = "revoked_token_ids"


def _announce_revoked(session: Session, token_ids: list[int]) -> None:
    session.info.setdefault(REVOKED_KEY, set()).update(token_ids)


@event.listens_for(Session, "after_commit")
def _after_commit(session) -> None:
    revoked = session.info.pop(REVOKED_KEY, None)
    callback = session.info.get("on_revoke")
    if revoked and callback is not None:
        callback(revoked)


@event.listens_for(Session, "after_rollback")
def _after_rollback(session) -> None:
    session.info.pop(REVOKED_KEY, None)


# Tablet pairing ---------------------------------------------------------------------------------------


def create_pairing_code(session: Session, *, participant_id: int, actor: str, minutes: float) -> tuple[str, datetime]:
    """A fresh 6-digit code for one participant; earlier unused codes for them stop working."""
    return issue_code(session, PairingCode, participant_id=participant_id, actor=actor, minutes=minutes)


def pair_tablet(session: Session, *, code: str, label: str, hours: float) -> tuple[str, int]:
    """Exchange a live pairing code for a tablet token scoped to its participant; returns (token, participant).

    Raises:
        PairingRejectedError: wrong, used or expired code.
    """
    now = utcnow()
    row = redeem_code(session, PairingCode, code, now)
    raw, token = token_row(
        AccessToken,
        hours=hours,
        now=now,
        kind="tablet",
        participant_id=row.participant_id,
        label=(label or "tablet")[:120],
    )
    session.add(token)
    session.flush()
    audit(session, actor=_actor(token), action="pair", entity="participant", entity_id=row.participant_id)
    session.commit()
    return raw, row.participant_id


def list_tablets(session: Session, *, participant_id: int) -> TabletsPublic:
    rows = list(
        session.exec(
            select(AccessToken)
            .where(AccessToken.kind == "tablet", AccessToken.participant_id == participant_id)
            .order_by(AccessToken.id)
        )
    )
    data = [TabletPublic.model_validate(row.model_dump()) for row in rows]
    return TabletsPublic(data=data, count=len(data))


def revoke_tablet(session: Session, *, tablet_id: int, actor: str) -> TabletPublic:
    row = session.get(AccessToken, tablet_id)
    if row is None or row.kind != "tablet":
        raise NotFoundError("tablet", tablet_id)
    revoke_token(session, token_id=tablet_id, actor=actor)
    session.refresh(row)
    return TabletPublic.model_validate(row.model_dump())


def revoke_participant_tablets(session: Session, *, participant_id: int, actor: str) -> int:
    """Unpair every tablet of a participant (on withdrawal or when their session ends)."""
    count = _revoke_where(session, (AccessToken.kind == "tablet") & (AccessToken.participant_id == participant_id))
    if count:
        audit(session, actor=actor, action="revoke", entity="participant", entity_id=participant_id, tablets=count)
    session.commit()
    return count
