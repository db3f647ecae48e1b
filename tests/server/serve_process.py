"""`hallway serve` as a child process, for the fault tests and the server benchmarks.

Starts the real command on a database, reads the one-time console token it prints, keeps reading what it
prints afterwards (a full pipe would block its logging and so the server) and stops it.
"""

from __future__ import annotations

import collections
import os
import re
import signal
import subprocess
import sys
import threading
from pathlib import Path


class ServeProcess:
    """One `hallway serve --port port` in ``workdir`` on ``database_url``, with extra environment ``env``."""

    def __init__(self, workdir: Path, port: int, database_url: str, **env: str) -> None:
        environment = {
            **os.environ,
            "DATABASE_URL": database_url,
            "HALLWAY_DATA_DIR": str(workdir / "data"),
            "HALLWAY_SIM_SPEED": "1",
            **env,
        }
        self.process = subprocess.Popen(
            [sys.executable, "-m", "server.cli", "serve", "--port", str(port)],
            env=environment, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=workdir,
        )
        self.base = f"http://127.0.0.1:{port}"
        self.output: collections.deque[str] = collections.deque(maxlen=200)
        self.token = None
        for line in self.process.stdout:
            self.output.append(line)
            match = re.search(r"/login\?token=(\S+)", line)
            if match:
                self.token = match.group(1)
                break
        self._drain = threading.Thread(target=lambda: self.output.extend(self.process.stdout), daemon=True)
        self._drain.start()
        if self.token is None:
            self.stop()
            raise RuntimeError("hallway serve did not print its console login link:\n" + "".join(self.output))

    def stop(self) -> str:
        """Stop the server (SIGINT, then SIGKILL after 15 s); returns the end of what it printed."""
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(timeout=15)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self._drain.join(timeout=5)
        return "".join(self.output)
