"""The supervisor's configuration: ``deploy/system.toml``, typed and checked at start."""

from __future__ import annotations

import importlib.util
import re
import tomllib
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from common.errors import ConfigError
from services.supervisor.core import RestartPolicy

_NAME = r"^[A-Za-z][A-Za-z0-9_.\-]{0,63}$"


class ServiceSpec(BaseModel):
    """One ``[[service]]`` table: a Python module run as its own process."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    name: str = Field(pattern=_NAME)
    module: str = Field(pattern=r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*$")
    args: tuple[str, ...] = ()
    env: dict[str, str] = Field(default_factory=dict)
    nice: int = Field(
        0, ge=0, le=19, description="lower scheduling priority (Unix niceness added), 0-19"
    )

    @field_validator("module")
    @classmethod
    def _importable(cls, module: str) -> str:
        try:
            found = importlib.util.find_spec(module)
        except ModuleNotFoundError:
            found = None
        if found is None:
            raise ValueError(f"module {module!r} cannot be found")
        return module


class RestartSpec(BaseModel):
    """The ``[restart]`` table: see :class:`services.supervisor.core.RestartPolicy`."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    max_restarts: int = Field(5, ge=0, le=1000)
    window: float = Field(30.0, ge=0.1, le=86400)
    backoff_initial: float = Field(0.1, ge=0, le=600)
    backoff_factor: float = Field(2.0, ge=1, le=10)
    backoff_max: float = Field(5.0, ge=0, le=3600)
    ready_timeout: float = Field(20.0, ge=0.1, le=3600)
    stop_grace: float = Field(3.0, ge=0, le=600)

    def policy(self) -> RestartPolicy:
        return RestartPolicy(**self.model_dump())


class SupervisorSpec(BaseModel):
    """The ``[supervisor]`` table."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    robot: str = Field("biron", pattern=_NAME)
    listen: tuple[str, ...] = ("tcp/127.0.0.1:7447",)
    state_period: float = Field(
        2.0, gt=0, le=3600, description="republish SystemState at least this often (s)"
    )


class SystemConfig(BaseModel):
    """The whole ``system.toml``."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    supervisor: SupervisorSpec = SupervisorSpec()
    restart: RestartSpec = RestartSpec()
    service: tuple[ServiceSpec, ...] = ()

    @model_validator(mode="after")
    def _unique(self) -> SystemConfig:
        names = [s.name for s in self.service]
        doubles = sorted({n for n in names if names.count(n) > 1})
        if doubles:
            raise ValueError(f"service names must be unique; repeated: {', '.join(doubles)}")
        if "supervisor" in names or "router" in names:
            raise ValueError("'supervisor' and 'router' are the supervisor's own names")
        return self


def parse_system(text: str, origin: str = "system.toml") -> SystemConfig:
    """Parse and check a system description; errors name the field and the value found."""
    try:
        data: dict[str, Any] = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{origin}: not valid TOML: {exc}") from None
    try:
        return SystemConfig.model_validate(data)
    except ValidationError as exc:
        problems = []
        for error in exc.errors():
            where = ".".join(str(p) for p in error["loc"])
            found = error.get("input")
            problems.append(f"{where}: {error['msg']} (found {found!r})")
        raise ConfigError(f"{origin}: " + "; ".join(problems)) from None


def load_system(path: Path) -> SystemConfig:
    """Read ``path`` (a ``system.toml``)."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"cannot read {path}: {exc.strerror}") from None
    return parse_system(text, str(path))


def loopback_of(endpoint: str) -> str:
    """How a local child reaches a router listening on ``endpoint``."""
    return re.sub(r"/(0\.0\.0\.0|\[::\]):", "/127.0.0.1:", endpoint)
