"""Response headers every answer carries: a content security policy, no framing, no sniffing, no referrer.

Pages load scripts only from ``/static`` (no inline script), so ``script-src 'self'`` holds for them;
styles may be inline because the report's matplotlib figures carry ``style`` attributes. The viser
client under ``/viewer/`` is a bundled React app that needs inline styles, blob workers and WebAssembly,
and it is framed by the console's own trial page, so it gets its own policy with ``frame-ancestors
'self'``; Swagger UI at ``/api/docs`` starts itself with one inline script. Everything else is never
framed. API answers and pages (which show participant data) are ``Cache-Control: no-store``; static
files keep their caching.
"""

from __future__ import annotations

import base64
import hashlib
import re
from functools import lru_cache
from pathlib import Path

from server.security.asgi import ScopedMiddleware

_COMMON = "default-src 'self'; base-uri 'none'; object-src 'none'; form-action 'self'"
PAGE_POLICY = (
    f"{_COMMON}; script-src 'self'; style-src 'self' 'unsafe-inline'; img-src 'self' data: blob:; "
    "font-src 'self' data:; connect-src 'self'; frame-src 'self'; frame-ancestors 'none'"
)


def _viewer_policy() -> str:
    # viser's client is one self-unpacking page: an inline loader (allowed by its hash) decompresses the
    # app with WebAssembly and adds it as a script, which 'strict-dynamic' lets the trusted loader do. The
    # bundled app builds some functions from strings at run time, hence 'unsafe-eval' on this path alone.
    hashes = " ".join(f"'sha256-{digest}'" for digest in viser_loader_hashes())
    return (
        f"{_COMMON}; script-src {hashes} 'strict-dynamic' 'unsafe-eval' 'wasm-unsafe-eval'; "
        "style-src 'self' 'unsafe-inline'; img-src 'self' data: blob:; font-src 'self' data:; "
        "connect-src 'self' data: blob:; worker-src 'self' blob:; frame-ancestors 'self'"
    )


@lru_cache(maxsize=1)
def viser_loader_hashes() -> tuple[str, ...]:
    """SHA-256 (base64) of each inline script of the installed viser client page, as CSP counts them."""
    import viser

    page = Path(viser.__file__).parent / "client" / "build" / "index.html"
    text = page.read_text(encoding="utf-8") if page.exists() else ""
    return tuple(
        base64.b64encode(hashlib.sha256(body.encode("utf-8")).digest()).decode("ascii")
        for body in _INLINE_SCRIPT.findall(text)
    )


_INLINE_SCRIPT = re.compile(r"<script(?![^>]*\bsrc=)[^>]*>(.*?)</script>", re.S)
DOCS_POLICY = (
    f"{_COMMON}; script-src 'self' 'unsafe-inline'; style-src 'self' 'unsafe-inline'; img-src 'self' data:; "
    "frame-ancestors 'none'"
)


def policy_for(path: str) -> tuple[str, str]:
    """(Content-Security-Policy, X-Frame-Options) for a request path."""
    if path.startswith("/viewer/") or path == "/viewer":
        return _viewer_policy(), "SAMEORIGIN"
    if path == "/api/docs" or path.startswith("/api/docs-assets"):
        return DOCS_POLICY, "DENY"
    return PAGE_POLICY, "DENY"


def _cacheable(path: str) -> bool:
    return path.startswith("/static/") or path.startswith("/api/docs-assets/")


class SecurityHeadersMiddleware(ScopedMiddleware):
    """Adds the headers above to every HTTP response start (a header the route set itself is kept)."""

    async def handle(self, scope, receive, send) -> None:
        path = scope.get("path", "")
        csp, frame = policy_for(path)
        extra = [
            (b"content-security-policy", csp.encode()),
            (b"x-frame-options", frame.encode()),
            (b"x-content-type-options", b"nosniff"),
            (b"referrer-policy", b"no-referrer"),
            (b"cross-origin-opener-policy", b"same-origin"),
        ]
        if not _cacheable(path):
            extra.append((b"cache-control", b"no-store"))

        async def send_with_headers(message) -> None:
            if message["type"] == "http.response.start":
                present = {name.lower() for name, _ in message.get("headers", [])}
                headers = list(message.get("headers", []))
                headers += [(name, value) for name, value in extra if name not in present]
                message = {**message, "headers": headers}
            await send(message)

        await self.app(scope, receive, send_with_headers)
