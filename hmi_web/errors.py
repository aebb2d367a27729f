"""The HMI's refusals, one class per answer: the services raise them, app.py's table (ERRORS) maps
each to its HTTP status once, and the message is the answer's {"detail": ...} sentence as it is.

This module imports nothing, so every part of hmi_web can raise them.
"""

from __future__ import annotations


class BadPath(ValueError):
    """A path that leaves what it may name: a program file outside the project, a dot segment."""


class NotLoggedIn(Exception):
    """No valid session: none sent, expired, or its user gone."""


class Forbidden(Exception):
    """The session's role is too low, or a change came without the session's CSRF token."""


class NotFound(LookupError):
    """No such tag, alarm, user, program file or audit text; the message names what was asked for."""


class WrongState(Exception):
    """The request is well formed but the thing is not in a state to take it (a read-only tag, the last
    admin)."""


class BadValue(ValueError):
    """A value that cannot be used (type, range, a name's form); the message names the tag or field."""


class Throttled(Exception):
    """A log-in in its account's or address's wait or lockout; the client may retry after `retry_after_s`."""

    def __init__(self, message: str, retry_after_s: int) -> None:
        super().__init__(message)
        self.headers = {"Retry-After": str(retry_after_s)}


class Unreachable(Exception):
    """A box the HMI talks to (the PLC, the rig, the engineering API) did not answer or refused."""


class NotConfigured(Exception):
    """A part the HMI was started without (--api, --plant)."""
