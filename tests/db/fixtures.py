"""Database fixtures shared by tests/db and tests/server: every database test runs on SQLite and PostgreSQL.

The PostgreSQL leg needs ``TEST_POSTGRES_URL`` (``.ci/run`` starts a throw-away server and sets it).
Without it those tests skip, saying so, except under CI (``CI`` set), where a missing server is a
failure. Each test session works in its own scratch database created from that URL, so concurrent
runs never touch each other's tables.
"""

from __future__ import annotations

import os
import shutil
import uuid

import pytest
from sqlalchemy import create_engine, text
from sqlalchemy.engine import make_url
from sqlmodel import Session, SQLModel

import db

BACKENDS = ["sqlite", pytest.param("postgresql", marks=pytest.mark.postgres)]
POSTGRES_ENV = "TEST_POSTGRES_URL"


@pytest.fixture(scope="session")
def postgres_url():
    """URL of a scratch PostgreSQL database for this test session (dropped at the end)."""
    base = os.environ.get(POSTGRES_ENV)
    if not base:
        if os.environ.get("CI"):
            pytest.fail(f"{POSTGRES_ENV} is not set under CI; .ci/run must start PostgreSQL")
        pytest.skip(f"{POSTGRES_ENV} is not set: the PostgreSQL leg needs a server (.ci/run starts one)")
    url = make_url(db.engine.normalize_url(base))
    name = f"hallway_test_{os.getpid()}_{uuid.uuid4().hex[:8]}"
    admin = create_engine(url, isolation_level="AUTOCOMMIT")
    with admin.connect() as connection:
        connection.execute(text(f'CREATE DATABASE "{name}"'))
    yield url.set(database=name).render_as_string(hide_password=False)
    with admin.connect() as connection:
        connection.execute(text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))
    admin.dispose()


def _reset_postgres(engine) -> None:
    with engine.begin() as connection:
        connection.execute(text("DROP SCHEMA public CASCADE"))
        connection.execute(text("CREATE SCHEMA public"))


@pytest.fixture(scope="session")
def sqlite_template(tmp_path_factory):
    """A migrated SQLite file that each test copies (migrating once per session keeps tests fast)."""
    path = tmp_path_factory.mktemp("template") / "hallway.sqlite3"
    engine = db.make_engine(f"sqlite:///{path}")
    db.upgrade(engine)
    engine.dispose()
    return path


def module_database(request, folder):
    """An engine on a freshly migrated database for a module-scoped fixture parametrised by ``BACKENDS``
    (SQLite: a copy of the template in ``folder``; PostgreSQL: the session's database, emptied first)."""
    if request.param == "sqlite":
        path = folder / "hallway.sqlite3"
        shutil.copyfile(request.getfixturevalue("sqlite_template"), path)
        return db.make_engine(f"sqlite:///{path}")
    engine = db.make_engine(request.getfixturevalue("postgres_url"))
    _reset_postgres(engine)
    db.upgrade(engine)
    return engine


@pytest.fixture(params=BACKENDS)
def backend(request) -> str:
    return request.param


@pytest.fixture
def empty_url(backend, request, tmp_path) -> str:
    """URL of an empty database (no tables) on the parametrised backend."""
    if backend == "sqlite":
        return f"sqlite:///{tmp_path / 'empty.sqlite3'}"
    url = request.getfixturevalue("postgres_url")
    engine = db.make_engine(url)
    _reset_postgres(engine)
    engine.dispose()
    return url


@pytest.fixture
def engine(backend, request, tmp_path):
    """An engine on a migrated database with no rows, on the parametrised backend."""
    if backend == "sqlite":
        path = tmp_path / "hallway.sqlite3"
        shutil.copyfile(request.getfixturevalue("sqlite_template"), path)
        engine = db.make_engine(f"sqlite:///{path}")
    else:
        engine = db.make_engine(request.getfixturevalue("postgres_url"))
        if db.schema_status(engine).state != "current":
            _reset_postgres(engine)
            db.upgrade(engine)
        tables = ", ".join(f'"{table.name}"' for table in SQLModel.metadata.sorted_tables)
        with engine.begin() as connection:
            # The audit log refuses TRUNCATE (migration 0004); its owner may lift that for a scratch reset.
            connection.execute(text('ALTER TABLE "audit_log" DISABLE TRIGGER USER'))
            connection.execute(text(f"TRUNCATE {tables} RESTART IDENTITY CASCADE"))
            connection.execute(text('ALTER TABLE "audit_log" ENABLE TRIGGER USER'))
    yield engine
    engine.dispose()


@pytest.fixture
def session(engine):
    with Session(engine, expire_on_commit=False) as session:
        yield session
