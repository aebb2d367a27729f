"""IEC 61131-3 edge detectors R_TRIG and F_TRIG, with the 3rd edition's ST bodies.

R_TRIG's M holds CLK and starts FALSE, so a CLK already TRUE on the first call is a rising edge
(as the counters' and TP's R_EDGE inputs). F_TRIG's M holds NOT CLK and starts TRUE, so only a
change of CLK from TRUE to FALSE is a falling edge: a CLK that is FALSE from the first call on
is none. (MatIEC's library, and so OpenPLC and Beremiz, starts M FALSE and pulses Q once on
such a first call.)
"""

from __future__ import annotations

from ._base import Block, block, inp, out, state


@block
class _Trigger(Block):
    """The parameters of both edge detectors."""

    CLK: bool = inp("BOOL", False)
    Q: bool = out("BOOL", False)


@block
class R_TRIG(_Trigger):
    """Q := CLK AND NOT M; M := CLK."""

    _m: bool = state(False)

    def __call__(self) -> None:
        clk = self.CLK
        self.Q = clk and not self._m
        self._m = clk


@block
class F_TRIG(_Trigger):
    """Q := NOT CLK AND NOT M; M := NOT CLK (M starts TRUE)."""

    _m: bool = state(True)

    def __call__(self) -> None:
        m = not self.CLK
        self.Q = m and not self._m
        self._m = m
