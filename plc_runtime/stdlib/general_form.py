"""GENERAL_FORM: the ECP executive's two-degree-of-freedom controller R u = T ref - S y.

The EA-722 lab manual enters every controller of its five rigs as three polynomials t, s, r in s
(or in z) at a sample time Ts of 4.42 ms or 8.84 ms. This block takes the same polynomials as
arrays of coefficients, highest power first, and runs them one sample per call. Polynomials in s
are discretised at TS by Tustin (the default) or by a zero-order hold; both come from
scipy.signal.cont2discrete, run once whenever a coefficient changes, never in the scan.
"""

from __future__ import annotations

import functools
import math
import warnings
from dataclasses import dataclass
from types import ModuleType

from plc_runtime.lang.values import to_real

from ._base import Block, block, inp, out, state

ORDER_MAX = 4
POLY_TYPE = f"ARRAY[0..{ORDER_MAX}] OF LREAL"
_ROOT_TOL = 1e-9


@functools.cache
def _signal() -> ModuleType:
    """scipy.signal, imported by the first GENERAL_FORM made: every program loads the library, few
    use this block, and the import takes seconds on a busy machine, too long to happen in a scan."""
    from scipy import signal

    return signal


def _zeros() -> list[float]:
    return [0.0] * (ORDER_MAX + 1)


@dataclass(frozen=True)
class Realisation:
    """x+ = A x + B [ref, y],  u = C x + D [ref, y]: the discrete controller, as plain lists."""

    a: list[list[float]]
    b: list[tuple[float, float]]
    c: list[float]
    d: tuple[float, float]
    rest: list[float] | None  # I - A inverted times B, per input: the state at rest, when it has one


class PolynomialError(ValueError):
    """A coefficient set the block cannot run; the message is the one-sentence STATUS."""


def _coefficients(name: str, values: list[float], order: int) -> list[float]:
    """The first order+1 coefficients of one input array; the ones past ORDER must be 0."""
    for i, v in enumerate(values):
        if not math.isfinite(v):
            raise PolynomialError(f"{name}[{i}] is not a finite number")
    for i in range(order + 1, len(values)):
        if values[i] != 0.0:
            raise PolynomialError(
                f"{name}[{i}] is {values[i]:g} but ORDER {order} uses {name}[0..{order}] only "
                f"(coefficients run from the highest power at {name}[0])"
            )
    return [float(v) for v in values[: order + 1]]


def realise(
    t: list[float],
    s: list[float],
    r: list[float],
    order: int,
    ts_s: float,
    z_domain: bool,
    zoh: bool,
    stable_r: bool,
) -> Realisation:
    """The discrete realisation of R u = T ref - S y, or PolynomialError saying what is wrong."""
    import numpy as np  # here, as scipy: a program without this block never loads numpy

    if not 0 <= order <= ORDER_MAX:
        raise PolynomialError(f"ORDER {order} is outside 0..{ORDER_MAX}")
    tc = _coefficients("T", t, order)
    sc = _coefficients("S", s, order)
    rc = _coefficients("R", r, order)
    if rc[0] == 0.0:
        raise PolynomialError(
            f"R[0], the leading coefficient of R at ORDER {order}, is 0: lower ORDER or correct R"
        )
    if not z_domain and ts_s <= 0.0:
        raise PolynomialError("TS must be above T#0s to discretise polynomials in s")
    if stable_r and order > 0:
        for root in np.roots(rc):
            if (abs(root) > 1.0 + _ROOT_TOL) if z_domain else (root.real > _ROOT_TOL * max(1.0, abs(root))):
                where = "outside the unit circle" if z_domain else "in the right half-plane"
                value = f"{root.real:.4g}" if root.imag == 0 else f"{complex(root):.4g}".strip("()")
                raise PolynomialError(
                    f"R has the root {'z' if z_domain else 's'} = {value} {where}, and STABLE_R asks for none"
                )
    if order == 0:
        gains = (tc[0] / rc[0], -sc[0] / rc[0])
        if not all(math.isfinite(g) for g in gains):
            raise PolynomialError("the coefficients overflow when realised; scale T, S and R")
        return Realisation([], [], [], gains, [])
    # tf2ss realises the one-input, two-output [T; -S] / R; its transpose (the dual) is the
    # two-input, one-output controller with the same transfer functions and R's order of states.
    overflow = PolynomialError("the coefficients overflow when realised; scale T, S and R")
    signal = _signal()
    with np.errstate(all="raise"), warnings.catch_warnings():
        warnings.simplefilter("ignore", signal.BadCoefficients)  # T or S of lower degree than R
        try:
            sa, sb, sc_, sd = signal.tf2ss(np.array([tc, [-v for v in sc]]), rc)
            a, b, c, d = sa.T, sc_.T, sb.T, sd.T
            if not z_domain:
                method = "zoh" if zoh else "bilinear"
                a, b, c, d, _ = signal.cont2discrete((a, b, c, d), ts_s, method=method)
        except np.linalg.LinAlgError:
            raise PolynomialError(
                "R has a root at s = 2/TS, where Tustin is undefined; change TS or R"
            ) from None
        except FloatingPointError:
            raise overflow from None
    if not all(np.all(np.isfinite(m)) for m in (a, b, c, d)):
        raise overflow
    # A root of R at s = 0 (z = 1) is an integrator: it has no rest state and starts from zero.
    integrator = abs(np.polyval(rc, 1.0 if z_domain else 0.0)) <= 1e-12 * sum(abs(v) for v in rc)
    rest_rows: list[float] | None = None
    if not integrator:
        with np.errstate(all="ignore"):
            try:
                rest = np.linalg.solve(np.eye(a.shape[0]) - a, b)
            except np.linalg.LinAlgError:
                rest = None
        if rest is not None and np.all(np.isfinite(rest)):
            rest_rows = rest.ravel().tolist()
    return Realisation(
        a.tolist(),
        [(float(row[0]), float(row[1])) for row in b],
        c.ravel().tolist(),
        (float(d[0, 0]), float(d[0, 1])),
        rest_rows,
    )


@block
class GENERAL_FORM(Block):
    """U from R(q) U = T(q) REF - S(q) Y, one sample per call (q = s discretised at TS, or z).

    T, S and R hold ORDER+1 coefficients from the highest power (T[0]) down; R[0] must not be 0,
    which makes the controller proper. The first call and RESET start the controller at rest at
    the current REF and Y; a change of any coefficient, ORDER, TS, Z_DOMAIN or ZOH restarts it
    the same way. ERROR is TRUE, U is 0 and STATUS says why while the inputs are not a controller
    the block can run or after U stopped being a finite number (RESET clears that).
    """

    RESET: bool = inp("BOOL", False)
    REF: float = inp("REAL", 0.0)
    Y: float = inp("REAL", 0.0)
    ORDER: int = inp("INT", 0)
    T: list[float] = inp(POLY_TYPE, 0.0, factory=_zeros)
    S: list[float] = inp(POLY_TYPE, 0.0, factory=_zeros)
    R: list[float] = inp(POLY_TYPE, 0.0, factory=_zeros)
    TS: int = inp("TIME", 0)
    Z_DOMAIN: bool = inp("BOOL", False)
    ZOH: bool = inp("BOOL", False)
    STABLE_R: bool = inp("BOOL", False)
    U: float = out("REAL", 0.0)
    ERROR: bool = out("BOOL", False)
    STATUS: str = out("STRING", "")
    _key: tuple[object, ...] | None = state(None)
    _real: Realisation | None = state(None)
    _x: list[float] = state(factory=list)
    _started: bool = state(False)
    _diverged: bool = state(False)

    def __post_init__(self) -> None:
        _signal()  # at instantiation (a deploy), never in the first scan

    def __call__(self) -> None:
        key = (
            self.ORDER, tuple(self.T), tuple(self.S), tuple(self.R),
            self.TS, self.Z_DOMAIN, self.ZOH, self.STABLE_R,
        )  # fmt: skip
        if key != self._key:
            self._configure(key)
        if self.RESET:
            self._started = False
            self._diverged = False
        real = self._real
        if real is None or self._diverged:
            self.ERROR = True
            self.U = 0.0
            return
        ref, y = float(self.REF), float(self.Y)
        if not self._started:
            self._start(real, ref, y)
        x = self._x
        u = real.d[0] * ref + real.d[1] * y
        for ci, xi in zip(real.c, x, strict=True):
            u += ci * xi
        self._x = [
            sum(aij * xj for aij, xj in zip(row, x, strict=True)) + bi[0] * ref + bi[1] * y
            for row, bi in zip(real.a, real.b, strict=True)
        ]
        out = to_real(u)
        if not math.isfinite(out):
            self._diverged = True
            self.ERROR = True
            self.U = 0.0
            self.STATUS = "U is no longer a finite number (the loop is unstable); RESET restarts it"
            return
        self.ERROR = False
        self.STATUS = ""
        self.U = out

    def _configure(self, key: tuple[object, ...]) -> None:
        self._key = key
        self._started = False
        self._diverged = False
        try:
            self._real = realise(
                list(self.T), list(self.S), list(self.R), int(self.ORDER), self.TS * 1e-6,
                bool(self.Z_DOMAIN), bool(self.ZOH), bool(self.STABLE_R),
            )  # fmt: skip
        except PolynomialError as exc:
            self._real = None
            self.STATUS = str(exc)

    def _start(self, real: Realisation, ref: float, y: float) -> None:
        """At rest: the fixed point x = A x + B w when there is one, else (an integrator) zero."""
        self._started = True
        n = len(real.c)
        if real.rest is None:
            self._x = [0.0] * n
        else:
            rest = real.rest
            self._x = [rest[2 * i] * ref + rest[2 * i + 1] * y for i in range(n)]
