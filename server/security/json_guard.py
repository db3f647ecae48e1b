"""JSON bodies hold only what every database can store: no NaN or ±Infinity (not JSON, and PostgreSQL's
JSON types refuse them), no NUL characters (PostgreSQL text refuses them, SQLite keeps them and cuts
strings short in other tools), no integer outside 64 bits (SQLite raises ``OverflowError``).

Python's ``json`` accepts all three, so a body that reaches the routes has been checked here first:
422 naming the field (``answers.rosas.competent``), before any route runs. Bodies are small (the size
limit runs first), so parsing twice costs nothing worth counting.
"""

from __future__ import annotations

import json
from typing import Any
from urllib.parse import parse_qsl

from server.security.asgi import ScopedMiddleware

INT64 = 2**63

_CONSTANTS = {"NaN", "Infinity", "-Infinity"}


class _Constant:
    def __init__(self, name: str) -> None:
        self.name = name


def problem_in(value: Any, path: str = "") -> tuple[str, str] | None:
    """(field, problem) for the first value the database cannot hold, or None."""
    here = path or "body"
    if isinstance(value, _Constant):
        return here, f"{value.name} is not a number (finite numbers only)"
    if isinstance(value, bool):
        return None
    if isinstance(value, int) and not -INT64 <= value < INT64:
        return here, f"integer out of range (allowed: {-INT64} to {INT64 - 1})"
    if isinstance(value, str) and "\x00" in value:
        return here, "NUL characters are not allowed"
    if isinstance(value, dict):
        for key, item in value.items():
            if "\x00" in key:
                return here, "NUL characters are not allowed in names"
            found = problem_in(item, f"{path}.{key}" if path else key)
            if found:
                return found
    if isinstance(value, list):
        for index, item in enumerate(value):
            found = problem_in(item, f"{path}.{index}" if path else str(index))
            if found:
                return found
    return None


def check_body(body: bytes) -> tuple[str, str] | None:
    """The first problem in a JSON body (None when it is fine, or not JSON: the route reports that)."""
    try:
        value = json.loads(body, parse_constant=_Constant)
    except (ValueError, RecursionError):
        return None
    return problem_in(value)


def address_problem(scope) -> tuple[str, str] | None:
    """A NUL in the path or a query value (PostgreSQL cannot compare text holding one)."""
    if "\x00" in scope.get("path", ""):
        return "path", "NUL characters are not allowed"
    for name, value in parse_qsl(scope.get("query_string", b"").decode("latin-1"), keep_blank_values=True):
        if "\x00" in name or "\x00" in value:
            return f"query.{name.replace(chr(0), '')[:40]}", "NUL characters are not allowed"
    return None


class JsonGuardMiddleware(ScopedMiddleware):
    handles = ("http", "websocket")

    async def handle(self, scope, receive, send) -> None:
        found = address_problem(scope)
        if found is not None and scope["type"] == "http":
            await _refuse(send, *found)
            return
        if scope["type"] != "http" or scope["method"] not in ("POST", "PUT", "PATCH", "DELETE"):
            await self.app(scope, receive, send)
            return
        content_type = dict(scope.get("headers", [])).get(b"content-type", b"").split(b";")[0].strip()
        if not (content_type == b"application/json" or content_type.endswith(b"+json")):
            await self.app(scope, receive, send)
            return
        chunks, more = [], True
        while more:
            message = await receive()
            if message["type"] == "http.disconnect":
                return
            chunks.append(message.get("body", b""))
            more = message.get("more_body", False)
        body = b"".join(chunks)
        found = check_body(body)
        if found is not None:
            field, problem = found
            detail = {
                "message": f"{field}: {problem}",
                "field": field,
                "problems": [{"field": field, "problem": problem}],
            }
            payload = json.dumps({"detail": detail}).encode()
            headers = [(b"content-type", b"application/json"), (b"content-length", str(len(payload)).encode())]
            await send({"type": "http.response.start", "status": 422, "headers": headers})
            await send({"type": "http.response.body", "body": payload})
            return
        replayed = False

        async def replay():
            nonlocal replayed
            if not replayed:
                replayed = True
                return {"type": "http.request", "body": body, "more_body": False}
            return await receive()

        await self.app(scope, replay, send)


async def _refuse(send, field: str, problem: str) -> None:
    """422 in the shape of every validation error (``server.app``): message, field, problems."""
    detail = {"message": f"{field}: {problem}", "field": field, "problems": [{"field": field, "problem": problem}]}
    payload = json.dumps({"detail": detail}).encode()
    headers = [(b"content-type", b"application/json"), (b"content-length", str(len(payload)).encode())]
    await send({"type": "http.response.start", "status": 422, "headers": headers})
    await send({"type": "http.response.body", "body": payload})
