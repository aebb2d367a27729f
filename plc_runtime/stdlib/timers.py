"""IEC 61131-3 timers TP, TON and TOF, and the real-time clock RTC, timed by the scan clock
(the scan's start time).

All three read PT on every call while they are timing and stop reading it once their output has
switched: a PT change takes effect on a running timer and leaves a finished one alone. A PT at or
below T#0s counts as T#0s.
"""

from __future__ import annotations

from ._base import Block, block, inp, out, state


@block
class _Timer(Block):
    """The parameters all three timers have."""

    IN: bool = inp("BOOL", False)
    PT: int = inp("TIME", 0)
    Q: bool = out("BOOL", False)
    ET: int = out("TIME", 0)


@block
class _Delay(_Timer):
    """What TON and TOF share: time from the first call of a phase until PT, with ET stopping at PT."""

    _start: int | None = state(None)

    def _timed_out(self) -> bool:
        """Advance ET in the running phase; True once PT has elapsed (ET then holds PT)."""
        now = self._clock.now_us
        start = self._start
        if start is None:
            self._start = start = now
        elapsed = now - start
        pt = self.PT
        if elapsed < pt:
            self.ET = elapsed
            return False
        self.ET = pt if pt > 0 else 0
        return True


@block
class TON(_Delay):
    """On delay: Q rises once IN has been TRUE for PT; ET counts from 0 and stops at PT."""

    def __call__(self) -> None:
        if self.IN:
            if not self.Q and self._timed_out():
                self.Q = True
        elif self._start is not None:  # IN fell: reset (an idle timer has nothing to write)
            self._start = None
            self.Q = False
            self.ET = 0


@block
class TOF(_Delay):
    """Off delay: Q follows IN up at once and falls PT after IN falls; ET stays at PT until IN rises."""

    def __call__(self) -> None:
        if self.IN:
            self._start = None
            self.Q = True
            self.ET = 0
        elif self.Q and self._timed_out():
            self.Q = False


@block
class TP(_Timer):
    """Pulse: a rising IN starts a pulse of length PT that no IN change shortens or retriggers.

    After the pulse ET holds PT while IN stays TRUE and returns to 0 when IN is FALSE.
    """

    _start: int | None = state(None)
    _prev_in: bool = state(False)

    def __call__(self) -> None:
        clk = self.IN
        now = self._clock.now_us
        start = self._start
        pt = self.PT
        if start is not None and now - start >= pt:
            start = self._start = None
            self.Q = False
            self.ET = pt if clk and pt > 0 else 0
        if start is not None:
            self.ET = now - start
        elif clk and not self._prev_in:
            # An edge on the scan that ends a pulse starts the next one: the timer is idle by then.
            if pt > 0:
                self._start = now
                self.Q = True
            self.ET = 0
        elif not clk:
            self.ET = 0
        self._prev_in = clk


@block
class RTC(Block):
    """Real-time clock (IEC 61131-3 2nd edition, kept by Beremiz and MatIEC): a rising IN sets CDT
    to PDT, which then advances with the scan clock while IN stays TRUE; Q is IN. While IN is
    FALSE, CDT holds its last value (the standard leaves it undefined)."""

    IN: bool = inp("BOOL", False)
    PDT: int = inp("DT", 0)
    Q: bool = out("BOOL", False)
    CDT: int = out("DT", 0)
    _offset: int | None = state(None)

    def __call__(self) -> None:
        now = self._clock.now_us
        if not self.IN:
            self._offset = None
        elif self._offset is None:
            self._offset = self.PDT - now
        if self._offset is not None:
            self.CDT = now + self._offset
        self.Q = self.IN
