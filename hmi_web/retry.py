"""Retrying an upstream (the engineering API): exponential backoff, and one log line per transition.

A runtime that is down for an hour must not be asked every 2 s nor fill the log with one line per
try: the delay doubles up to a ceiling and starts again from the first delay after a success, and
the log says once that the link is lost and once that it is back.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

FIRST_S = 0.5
MAX_S = 10.0


@dataclass
class Backoff:
    """Delays first_s, 2 first_s, 4 first_s, ... up to max_s; `reset` after a success."""

    first_s: float = FIRST_S
    max_s: float = MAX_S
    _next_s: float = field(init=False)

    def __post_init__(self) -> None:
        self._next_s = self.first_s

    def delay(self) -> float:
        """The delay before the next try; each call doubles the one after it."""
        delay = self._next_s
        self._next_s = min(self._next_s * 2, self.max_s)
        return delay

    def reset(self) -> None:
        self._next_s = self.first_s


@dataclass
class LinkLog:
    """Logs a link going down and coming back, once each, however many tries see it.

    `up` is None until the first try: a link that answers at once is not "restored"."""

    log: logging.Logger
    restored: str  # the line logged when it works again
    up: bool | None = None

    def failed(self, reason: str) -> None:
        """`reason` is the error's sentence (it names the upstream and its address)."""
        if self.up is not False:
            self.log.warning("%s; retrying with exponential backoff", reason)
        self.up = False

    def succeeded(self) -> None:
        if self.up is False:  # a warning too: whoever read the first line needs the end of the outage
            self.log.warning("%s", self.restored)
        self.up = True
