"""Ball arithmetic that ``controller/``'s numpy code runs on: values and slopes over a box.

A :class:`Jet` is a function's value over a box and its first partial derivatives there, each
an ``arb`` ball of python-flint (Arb: every operation rounded outward by the library). numpy's
object loops call a method of the element's own name (``np.sin(x)`` calls ``x.sin()``), so
``controller/``'s functions, written for float arrays, evaluate on object arrays of jets
unchanged. A jet whose components are jets carries second derivatives.

Two things plain ``arb`` does not do, and a proof needs:

- A comparison of overlapping balls is *undecided*: ``arb`` answers ``False`` (the branch
  ``np.where`` then takes holds at some points of the ball only), a jet raises
  :class:`Undecided`, and the box is split.
- A jet's slopes are derivatives only where every operation is differentiable on the whole
  ball: ``abs`` of a ball about 0 gives slopes ``nan``, ``arctan2`` refuses a ball that meets
  its branch cut, and a division by a ball about 0 is not finite. A finite jet is therefore the
  value and derivative of a function smooth on the box (the mean value theorem applies).
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import numbers
from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np
from flint import arb, ctx
from numpy.typing import NDArray

from controller import Robot

Array = NDArray[np.float64]


class Undecided(ArithmeticError):
    """A comparison whose answer differs between points of the balls compared."""


@contextlib.contextmanager
def precision(bits: int) -> Iterator[None]:
    """python-flint's working precision set to ``bits`` inside the block, restored after."""
    before = ctx.prec
    ctx.prec = bits
    try:
        yield
    finally:
        ctx.prec = before


def ball(low: float, high: float) -> arb:
    """The ball ``arb(mid, rad)`` that covers ``[low, high]``.

    Midpoint and radius are formed in ``arb`` (exact for doubles at the working precision of
    this package), and ``arb`` rounds the radius up when it stores it.
    """
    lo, hi = arb(low), arb(high)
    return arb((lo + hi) / 2, (hi - lo) / 2)


def leaf(x: Any) -> arb:
    """The innermost ball of a value: a jet's value's value, down to the ``arb``."""
    while isinstance(x, Jet):
        x = x.value
    out: arb = x
    return out


def lower_float(x: arb) -> float:
    """A double at or below every point of ``x`` (``-inf`` for a ball that is not finite)."""
    if not x.is_finite():
        return -math.inf
    low = x.lower()
    out = float(low)
    if arb(out) > low:
        out = math.nextafter(out, -math.inf)
    return out


def upper_float(x: arb) -> float:
    """A double at or above every point of ``x`` (``inf`` for a ball that is not finite)."""
    return -lower_float(-x)


def finite(x: Any) -> bool:
    """Whether a value and all its slopes, at every depth, are finite balls."""
    if isinstance(x, Jet):
        return finite(x.value) and all(finite(s) for s in x.slopes)
    if isinstance(x, arb):
        return bool(x.is_finite())
    return isinstance(x, numbers.Real) and math.isfinite(float(x))


def _coerce(x: object) -> arb | Jet | None:
    if isinstance(x, Jet | arb):
        return x
    if isinstance(x, bool):
        return None
    if isinstance(x, numbers.Integral):
        return arb(int(x))
    if isinstance(x, numbers.Real):
        return arb(float(x))  # a double is exact in arb
    return None


def _call(name: str, x: arb | Jet) -> Any:
    """``x.name()``, by numpy's name for a jet and by Arb's for a ball."""
    if isinstance(x, Jet):
        return getattr(x, name)()
    return getattr(x, _ARB_NAMES.get(name, name))()


_ARB_NAMES = {"arctan": "atan", "arccos": "acos", "arcsin": "asin"}


def power(x: Any, n: int) -> Any:
    """``x**n`` for an integer ``n >= 0``, tight for a ball about 0.

    python-flint's ``arb ** int`` goes through ``exp(n log x)``, which is ``nan`` on a ball
    that holds 0, and a product of a ball with itself counts it twice (``x * x`` of ``[-1, 1]``
    is ``[-1, 1]``): an even power of a ball about 0 is ``[0, |x|max^n]``, the rest repeated
    products. A jet's power is the jet's own (its value by this function).
    """
    if isinstance(x, Jet):
        return x**n
    if not isinstance(x, arb):
        return x**n
    if n % 2 == 0 and n > 0 and x.contains(0):
        return arb(0).union(_products(arb(x.abs_upper()), n))
    return _products(x, n)


def _products(x: arb, n: int) -> arb:
    result: arb | None = None
    base = x
    while n:
        if n & 1:
            result = base if result is None else result * base
        n >>= 1
        if n:
            base = base * base
    return arb(1) if result is None else result


def _decide(less: bool, not_less: bool) -> bool:
    if less:
        return True
    if not_less:
        return False
    raise Undecided("the balls compared overlap")


class Jet:
    """A value over a box and its partial derivatives there, as balls (or jets).

    Parameters
    ----------
    value
        The value's ball (an ``arb``, or a :class:`Jet` for higher derivatives).
    slopes
        One partial derivative per direction of the box; none for a plain strict ball.
    """

    __slots__ = ("slopes", "value")
    __hash__ = None  # type: ignore[assignment]

    def __init__(self, value: arb | Jet, slopes: Sequence[Any] = ()) -> None:
        self.value = value
        self.slopes = tuple(slopes)

    @classmethod
    def variables(cls, balls: Sequence[arb]) -> list[Jet]:
        """One jet per ball, the ``k``-th with slope 1 in direction ``k`` and 0 in the others."""
        n = len(balls)
        return [cls(b, [arb(int(i == k)) for i in range(n)]) for k, b in enumerate(balls)]

    def __repr__(self) -> str:
        return f"Jet({self.value!r}, {list(self.slopes)!r})"

    def _lift(self, other: object) -> Jet | None:
        value = _coerce(other)
        if value is None:
            return None
        if isinstance(value, Jet):
            if len(value.slopes) != len(self.slopes):
                raise ValueError("jets of different dimensions")
            return value
        return Jet(value, [0] * len(self.slopes))

    def _map(self, value: Any, derivative: Any) -> Jet:
        return Jet(value, [derivative * s for s in self.slopes])

    # -- arithmetic ------------------------------------------------------------------------

    def __add__(self, other: object) -> Jet:
        b = self._lift(other)
        if b is None:
            return NotImplemented
        return Jet(
            self.value + b.value, [s + t for s, t in zip(self.slopes, b.slopes, strict=True)]
        )

    __radd__ = __add__

    def __neg__(self) -> Jet:
        return Jet(-self.value, [-s for s in self.slopes])

    def __pos__(self) -> Jet:
        return self

    def __sub__(self, other: object) -> Jet:
        b = self._lift(other)
        if b is None:
            return NotImplemented
        return self + (-b)

    def __rsub__(self, other: object) -> Jet:
        b = self._lift(other)
        if b is None:
            return NotImplemented
        return b + (-self)

    def __mul__(self, other: object) -> Jet:
        b = self._lift(other)
        if b is None:
            return NotImplemented
        u, v = self.value, b.value
        return Jet(u * v, [s * v + u * t for s, t in zip(self.slopes, b.slopes, strict=True)])

    __rmul__ = __mul__

    def __truediv__(self, other: object) -> Jet:
        b = self._lift(other)
        if b is None:
            return NotImplemented
        quotient = self.value / b.value
        return Jet(
            quotient,
            [(s - quotient * t) / b.value for s, t in zip(self.slopes, b.slopes, strict=True)],
        )

    def __rtruediv__(self, other: object) -> Jet:
        b = self._lift(other)
        if b is None:
            return NotImplemented
        return b / self

    def __pow__(self, exponent: object) -> Jet:
        if isinstance(exponent, bool) or not isinstance(exponent, numbers.Real):
            return NotImplemented
        if float(exponent).is_integer():
            n = int(float(exponent))
        else:
            if not leaf(self.value) > 0:
                raise Undecided("a real power of a ball that is not positive")
            p = float(exponent)
            return self._map(self.value**p, p * self.value ** (p - 1))
        if n == 0:
            return Jet(arb(1), [0] * len(self.slopes))
        if n < 0:
            return Jet(arb(1), [0] * len(self.slopes)) / self ** (-n)
        return self._map(power(self.value, n), n * power(self.value, n - 1))

    # -- the functions numpy's object loops call -------------------------------------------

    def sin(self) -> Jet:
        return self._map(_call("sin", self.value), _call("cos", self.value))

    def cos(self) -> Jet:
        return self._map(_call("cos", self.value), -_call("sin", self.value))

    def tan(self) -> Jet:
        t = _call("tan", self.value)
        return self._map(t, 1 + t * t)

    def exp(self) -> Jet:
        e = _call("exp", self.value)
        return self._map(e, e)

    def expm1(self) -> Jet:
        return self._map(_call("expm1", self.value), _call("exp", self.value))

    def log(self) -> Jet:
        return self._map(_call("log", self.value), 1 / self.value)

    def log1p(self) -> Jet:
        return self._map(_call("log1p", self.value), 1 / (1 + self.value))

    def sqrt(self) -> Jet:
        root = _call("sqrt", self.value)
        return self._map(root, 1 / (2 * root))

    def tanh(self) -> Jet:
        t = _call("tanh", self.value)
        return self._map(t, 1 - t * t)

    def sinh(self) -> Jet:
        return self._map(_call("sinh", self.value), _call("cosh", self.value))

    def cosh(self) -> Jet:
        return self._map(_call("cosh", self.value), _call("sinh", self.value))

    def arctan(self) -> Jet:
        return self._map(_call("arctan", self.value), 1 / (1 + self.value * self.value))

    def arcsin(self) -> Jet:
        root = _call("sqrt", 1 - self.value * self.value)
        return self._map(_call("arcsin", self.value), 1 / root)

    def arccos(self) -> Jet:
        root = _call("sqrt", 1 - self.value * self.value)
        return self._map(_call("arccos", self.value), -1 / root)

    def arctan2(self, other: object) -> Jet:
        """``atan2(self, other)``, refused on a ball that meets the branch cut ``y = 0, x <= 0``."""
        x = self._lift(other)
        if x is None:
            raise TypeError(f"atan2 of a Jet and {type(other).__name__}")
        y = self
        if not (leaf(x.value) > 0 or leaf(y.value) > 0 or leaf(y.value) < 0):
            raise Undecided("atan2 on a ball that meets its branch cut")
        if isinstance(y.value, Jet):
            angle: Any = y.value.arctan2(x.value)
        else:
            angle = arb.atan2(y.value, leaf(x.value))
        norm = x.value * x.value + y.value * y.value
        slopes = [
            (x.value * dy - y.value * dx) / norm for dy, dx in zip(y.slopes, x.slopes, strict=True)
        ]
        return Jet(angle, slopes)

    def __abs__(self) -> Jet:
        ball_ = leaf(self.value)
        if ball_ > 0:
            return self
        if ball_ < 0:
            return -self
        # |x| is not differentiable at 0: the value is right, the slopes are poison.
        magnitude: Any = abs(self.value)
        return Jet(magnitude, [arb.nan()] * len(self.slopes))

    # -- comparisons: decided on the whole ball, or Undecided ------------------------------

    def _ball_of(self, other: object) -> arb:
        value = _coerce(other)
        if value is None:
            raise TypeError(f"cannot compare a Jet with {type(other).__name__}")
        return leaf(value)

    def __lt__(self, other: object) -> bool:
        a, b = leaf(self), self._ball_of(other)
        return _decide(a < b, a >= b)

    def __le__(self, other: object) -> bool:
        a, b = leaf(self), self._ball_of(other)
        return _decide(a <= b, a > b)

    def __gt__(self, other: object) -> bool:
        a, b = leaf(self), self._ball_of(other)
        return _decide(a > b, a <= b)

    def __ge__(self, other: object) -> bool:
        a, b = leaf(self), self._ball_of(other)
        return _decide(a >= b, a < b)

    def __eq__(self, other: object) -> bool:
        if other is self:
            return True  # one variable: equal at every point of its ball
        a, b = leaf(self), self._ball_of(other)
        return _decide(a == b, a != b)

    def __ne__(self, other: object) -> bool:
        return not self.__eq__(other)

    def __bool__(self) -> bool:
        return self != 0


def objects(values: Sequence[Any]) -> NDArray[Any]:
    """A 1-d object array holding ``values`` as they are (numpy would unpack a sequence)."""
    out = np.empty(len(values), dtype=object)
    for i, v in enumerate(values):
        out[i] = v
    return out


def first(values: Any) -> Any:
    """The single element a function of a one-element object array returned."""
    return np.asarray(values, dtype=object).reshape(-1)[0]


def ball_robot(robot: Robot) -> Robot:
    """``robot`` with every parameter an exact ball, so that ``controller/``'s own arithmetic on
    them (``l1**2``, ``2 l1 l2``) is rounded outward too, not in double precision."""
    changes: dict[str, Any] = {
        f.name: arb(float(getattr(robot, f.name)))
        for f in dataclasses.fields(robot)
        if f.name != "base"
    }
    changes["base"] = tuple(arb(float(b)) for b in robot.base)
    return dataclasses.replace(robot, **changes)
