"""The one small exception hierarchy of the project.

Libraries raise these; only a ``__main__`` turns them into an exit code.
"""

from __future__ import annotations


class HriError(Exception):
    """Base of every error the project raises on purpose."""


class ConfigError(HriError, ValueError):
    """A configuration value is missing or out of its allowed range."""


class Rejected(HriError):
    """An input from outside was refused; ``code`` says why in one word.

    Codes: ``malformed`` (not well-formed XML), ``hostile`` (DOCTYPE, entities,
    processing instructions, XInclude, excessive nesting), ``oversized`` (over
    the size limit of its message type), ``invalid`` (fails its schema or a
    model check), ``unexpected`` (a valid document of the wrong type), and
    ``unknown`` (a root element no schema declares).
    """

    CODES = ("malformed", "hostile", "oversized", "invalid", "unexpected", "unknown")

    def __init__(self, code: str, reason: str) -> None:
        if code not in self.CODES:
            raise ValueError(f"unknown rejection code {code!r}; allowed: {', '.join(self.CODES)}")
        super().__init__(f"{code}: {reason}")
        self.code = code
        self.reason = reason


class ContractError(HriError):
    """A document we produced breaks its own schema: a bug on our side, never input."""


class BusError(HriError):
    """The bus could not do what was asked (no session, no reply, remote error)."""


class BusTimeout(BusError, TimeoutError):
    """A request got no reply within its timeout."""


class RemoteError(BusError):
    """A queryable answered a request with an ``Error`` document."""

    def __init__(self, key: str, code: str, reason: str) -> None:
        super().__init__(f"{key} answered {code}: {reason}")
        self.key = key
        self.code = code
        self.reason = reason


class RecordingError(HriError):
    """A recording file is not one we read, or is damaged from byte ``offset`` on.

    Everything before ``offset`` is valid and can still be played.
    """

    def __init__(self, path: str, offset: int, reason: str) -> None:
        super().__init__(f"{path}, at byte {offset}: {reason}")
        self.path = path
        self.offset = offset
        self.reason = reason
