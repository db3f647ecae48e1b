"""Adding audit-log entries inside the caller's transaction (the entry commits with the change it records),
chained by hash to the entry before; reading, filtering and verifying the trail.

Chaining needs the previous entry, and two transactions must not both chain to the same one: the new
row is inserted first (on SQLite that takes the database's single write lock, so every earlier entry is
committed), and on PostgreSQL a transaction-scoped advisory lock orders writers the same way. Then the
row is sealed with its ``prev_sha256`` and ``sha256``, the one update the triggers allow.
"""

from __future__ import annotations

from contextvars import ContextVar
from dataclasses import asdict, dataclass
from datetime import datetime
from typing import Any

from sqlalchemy import text
from sqlmodel import Session, func, select

from db import GENESIS, canonical_detail, row_digest
from db.models import AuditLog, utcnow

_CHAIN_LOCK = 0x68616C6C  # pg_advisory_xact_lock key for the audit chain
# The address of the HTTP client being served (set per request by ``server.security``), recorded with
# every entry that request writes; None for the CLI and the server's own background work.
REQUEST_CLIENT: ContextVar[str | None] = ContextVar("audit_request_client", default=None)


def audit(
    session: Session,
    *,
    actor: str,
    action: str,
    entity: str,
    entity_id: int | None = None,
    client: str | None = None,
    **detail: Any,
) -> AuditLog:
    """Add one entry; ``detail`` holds identifiers, choices, reasons and before/after values, never
    free-text answers. Flushes the session (the entry needs its id to be chained)."""
    entry = AuditLog(
        at=utcnow(),
        actor=actor[:64],
        action=action[:32],
        entity=entity[:32],
        entity_id=entity_id,
        client=(client or REQUEST_CLIENT.get() or "")[:64] or None,
        detail=canonical_detail(detail),
    )
    if session.get_bind().dialect.name == "postgresql":
        session.execute(text("SELECT pg_advisory_xact_lock(:key)"), {"key": _CHAIN_LOCK})
    session.add(entry)
    session.flush()
    prev = session.exec(
        select(AuditLog.sha256).where(AuditLog.id < entry.id).order_by(AuditLog.id.desc()).limit(1)
    ).first()
    entry.prev_sha256 = prev or GENESIS
    entry.sha256 = row_digest(entry.prev_sha256, entry)
    session.add(entry)
    session.flush()
    return entry


@dataclass(frozen=True)
class AuditFilter:
    """Which entries to read: those matching every field that is set (``since`` inclusive, ``until`` not)."""

    entity: str | None = None
    entity_id: int | None = None
    actor: str | None = None
    action: str | None = None
    since: datetime | None = None
    until: datetime | None = None

    def conditions(self) -> list:
        """The ``where`` clauses on ``AuditLog``, one per field that is set."""
        found = []
        for column, value in (
            (AuditLog.entity, self.entity),
            (AuditLog.entity_id, self.entity_id),
            (AuditLog.actor, self.actor),
            (AuditLog.action, self.action),
        ):
            if value is not None:
                found.append(column == value)
        if self.since is not None:
            found.append(AuditLog.at >= self.since)
        if self.until is not None:
            found.append(AuditLog.at < self.until)
        return found

    def given(self) -> dict[str, str]:
        """The fields that are set, as text (how a download records the selection it wrote)."""
        return {name: str(value) for name, value in asdict(self).items() if value is not None}


EVERY_ENTRY = AuditFilter()


def add_audited(session: Session, new: Any, /, *, actor: str, action: str, entity: str, **detail: Any) -> Any:
    """Add the ``new`` row and audit its creation under the id it gets (the flush gives it one)."""
    session.add(new)
    session.flush()
    audit(session, actor=actor, action=action, entity=entity, entity_id=new.id, **detail)
    return new


def audit_trail(session: Session, *, offset: int = 0, limit: int | None = None, **filters: Any) -> list[AuditLog]:
    """Entries in the order they were written, filtered by the ``AuditFilter`` fields given."""
    return audit_page(session, AuditFilter(**filters), offset=offset, limit=limit)[0]


def audit_page(
    session: Session, filters: AuditFilter = EVERY_ENTRY, *, offset: int = 0, limit: int | None = None
) -> tuple[list[AuditLog], int]:
    """One page of the filtered entries, oldest first, and how many match in all."""
    query = select(AuditLog)
    conditions = filters.conditions()
    if conditions:
        query = query.where(*conditions)
    total = session.exec(select(func.count()).select_from(query.subquery())).one()
    query = query.order_by(AuditLog.id).offset(offset)
    if limit is not None:
        query = query.limit(limit)
    return list(session.exec(query)), total


@dataclass(frozen=True)
class ChainReport:
    """What ``verify_chain`` found: ``ok``, how many records it checked, the first broken one and why."""

    ok: bool
    records: int
    last_sha256: str
    broken_id: int | None = None
    problem: str = ""


def verify_chain(session: Session, *, batch: int = 1000) -> ChainReport:
    """Recompute every record's hash in id order and check each links to the one before."""
    prev, count, last_id = GENESIS, 0, 0
    while True:
        rows = list(session.exec(select(AuditLog).where(AuditLog.id > last_id).order_by(AuditLog.id).limit(batch)))
        if not rows:
            return ChainReport(True, count, prev)
        for row in rows:
            if row.prev_sha256 != prev:
                why = "is not linked to the record before it (a record was removed or inserted)"
                return ChainReport(False, count, prev, row.id, f"record {row.id} {why}")
            if row.sha256 != row_digest(prev, row):
                return ChainReport(False, count, prev, row.id, f"record {row.id} was changed after it was written")
            prev, count, last_id = row.sha256, count + 1, row.id
