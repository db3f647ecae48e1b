"""The server's configuration: one ``BaseSettings`` class read from the environment (and ``.env``).

Read it through ``get_settings()``; it is cached, and tests call ``get_settings.cache_clear()`` after
changing the environment. Nothing is built at import time. Each of the study server's own options is read
from ``HALLWAY_`` + its field name in capitals (``HALLWAY_ROBOT_LINK=dds`` or ``ros2`` on the lab machine);
``ENVIRONMENT`` and ``DATABASE_URL`` keep their plain names. A test building ``Settings(...)`` directly gives
them by field name.
"""

from __future__ import annotations

import socket
from functools import lru_cache
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field, field_validator, model_validator
from pydantic_settings import BaseSettings, NoDecode, SettingsConfigDict

from db import DEFAULT_DATABASE_URL, normalize_url

WEB_DIR = Path(__file__).resolve().parent.parent / "web"
MIB = 1024 * 1024
# A comma-separated list in the environment (``HALLWAY_ALLOWED_ORIGINS=https://a,https://b``).
CommaList = Annotated[list[str], NoDecode]


class Settings(BaseSettings):
    """Configuration with the embedded defaults (SQLite under ./data/, development mode, simulated robot)."""

    model_config = SettingsConfigDict(
        env_prefix="HALLWAY_", env_file=".env", env_file_encoding="utf-8", extra="ignore", populate_by_name=True
    )

    environment: Literal["development", "production", "test"] = Field(
        default="development", validation_alias="ENVIRONMENT"
    )
    database_url: str = Field(default=DEFAULT_DATABASE_URL, validation_alias="DATABASE_URL")

    host: str = "127.0.0.1"
    port: int = Field(default=8000, ge=1, le=65535)
    data_dir: Path = Path("data")
    web_dir: Path = WEB_DIR
    seed_demo: bool = True

    robot_link: Literal["sim", "ros2", "dds"] = "sim"
    link_options: dict[str, Any] = Field(
        default_factory=dict,
        description="fields of SimConfig / RosLinkConfig (ros2, dds), as JSON (e.g. topic names on the robot)",
    )
    controller_process: bool = Field(
        default=True,
        description="start the supervised controller process (off only for tests that need no robot)",
    )
    sim_speed: float = Field(
        default=1.0,
        ge=0.0,
        le=1000.0,
        description="simulated trial time per wall-clock second; 0 runs as fast as the CPU allows",
    )
    controller_overrides: dict[str, Any] = Field(
        default_factory=dict,
        description="controller settings applied to every trial on top of its stored configuration",
    )
    virtual_workers: int = Field(
        default=2,
        ge=0,
        le=64,
        description="local Ray CPUs of a virtual study started from the console; 0 turns them off on this server",
    )
    heartbeat_s: float = Field(default=0.1, gt=0.0, le=1.0)
    server_lost_s: float = Field(
        default=2.0,
        gt=0.0,
        le=10.0,
        description=(
            "the controller process stops the robot and exits after this long without a heartbeat from a "
            "hung server (a server that dies closes the pipe, which stops the robot at once)"
        ),
    )
    sim_phone: dict[str, Any] | None = Field(
        default=None,
        description=(
            "with the simulated robot, a simulated distraction phone answers for participants who have no "
            'phone paired, as JSON: {"accuracy": 0.9, "latency_s": 4.0, "latency_sd": 0.35}'
        ),
    )
    controller_lost_s: float = Field(default=2.0, gt=0.0, le=30.0)
    auto_go_delay_s: float = Field(default=1.0, ge=0.0, le=60.0)

    session_hours: float = Field(default=12.0, gt=0.0, le=24.0 * 30)
    tablet_hours: float = Field(default=4.0, gt=0.0, le=24.0 * 7)
    pairing_minutes: float = Field(default=10.0, gt=0.0, le=120.0)
    pairing_attempts: int = Field(
        default=5,
        ge=1,
        le=1000,
        description="failed pairing or login attempts allowed per client per minute",
    )
    cookie_secure: bool = Field(
        default=False,
        description="mark cookies Secure (only when the server is reached over HTTPS)",
    )

    allowed_origins: CommaList = Field(
        default_factory=list,
        description="origins besides the server's own whose pages may change state (e.g. https://lab.example)",
    )
    max_body_bytes: int = Field(
        default=MIB,
        ge=1024,
        le=1024 * MIB,
        description="largest request body accepted; larger ones get 413 before they are read",
    )
    session_idle_minutes: float = Field(
        default=60.0,
        gt=0.0,
        le=24.0 * 60,
        description="a console session unused for this long ends (tablets are bounded by tablet_hours)",
    )
    driver_command_timeout_s: float | None = Field(
        default=None,
        gt=0.0,
        le=10.0,
        description=(
            "the ros2 base driver's own command timeout (it stops when no twist arrives for this long); "
            "declares a stop path that works when the controller process dies"
        ),
    )
    trusted_proxies: CommaList = Field(
        default_factory=list,
        description="addresses of reverse proxies whose X-Forwarded-For is believed (none by default)",
    )

    @field_validator("allowed_origins", "trusted_proxies", mode="before")
    @classmethod
    def _comma_list(cls, value: Any) -> Any:
        if isinstance(value, str):
            return [part.strip() for part in value.split(",") if part.strip()]
        return value

    @model_validator(mode="after")
    def _database_in_data_dir(self) -> Settings:
        """Without ``DATABASE_URL`` the SQLite database lives in ``HALLWAY_DATA_DIR`` (beside controller.log)."""
        if "database_url" not in self.model_fields_set:
            self.database_url = f"sqlite:///{self.data_dir / 'hallway.sqlite3'}"
        return self

    @field_validator("database_url")
    @classmethod
    def _known_backend(cls, value: str) -> str:
        normalize_url(value)
        return value


@lru_cache
def get_settings() -> Settings:
    """The process-wide settings (cached; clear the cache to re-read the environment)."""
    return Settings()


def lan_address() -> str:
    """This machine's address on the lab network (no packet is sent: UDP connect only picks a route)."""
    probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        probe.connect(("10.255.255.255", 1))
        return probe.getsockname()[0]
    except OSError:
        return "127.0.0.1"
    finally:
        probe.close()
