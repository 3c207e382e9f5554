"""sympy expressions that ``controller/``'s numpy code runs on, and exact identities of them.

A :class:`Symbolic` wraps a sympy expression with the methods numpy's object loops call
(``np.sin(x)`` calls ``x.sin()``), so that ``controller/``'s functions, unchanged, build the
expressions they compute. A double that enters (a constant of the code) becomes the rational
number it is exactly. A comparison is decided for every value of the expression's symbol in a
stated domain (sympy's ``solveset``), or raises :class:`~verification.proofs._balls.Undecided`:
a branch taken on part of the domain only is not an expression of the whole.

:func:`vanishes` decides whether an expression in angles is identically zero: sines and cosines
of sums expanded, ``sin q_k``, ``cos q_k`` made variables ``s_k``, ``c_k``, the numerator of the
rational function reduced modulo the Groebner basis of ``s_k^2 + c_k^2 - 1``. A zero remainder
is a proof wherever the denominator is not zero.
"""

from __future__ import annotations

import numbers
from collections.abc import Sequence
from typing import Any

import sympy as sp

from verification.proofs._balls import Undecided, power


def exact(value: object) -> sp.Expr | None:
    """``value`` as an exact sympy number or expression; ``None`` for what is not a number."""
    if isinstance(value, Symbolic):
        return value.expr
    if isinstance(value, sp.Expr):
        return value
    if isinstance(value, bool):
        return None
    if isinstance(value, numbers.Integral):
        return sp.Integer(int(value))
    if isinstance(value, numbers.Real):
        return sp.Rational(float(value))  # the double's exact binary value
    return None


class Symbolic:
    """A sympy expression, with the domain of its symbol that comparisons are decided on.

    Parameters
    ----------
    expr
        The expression.
    domain
        ``(symbol, set)``: comparisons must hold, or fail, for every value of ``symbol`` in
        ``set``; ``None`` for expressions no comparison may be made on.
    """

    __slots__ = ("domain", "expr")
    __hash__ = None  # type: ignore[assignment]

    def __init__(self, expr: Any, domain: tuple[sp.Symbol, sp.Set] | None = None) -> None:
        lifted = exact(expr)
        if lifted is None:
            raise TypeError(f"not a number or an expression: {expr!r}")
        self.expr: sp.Expr = lifted
        self.domain = domain

    def __repr__(self) -> str:
        return f"Symbolic({self.expr})"

    def _new(self, expr: Any) -> Symbolic:
        return Symbolic(expr, self.domain)

    def _other(self, other: object) -> sp.Expr | None:
        return exact(other)

    def __add__(self, other: object) -> Symbolic:
        b = self._other(other)
        return NotImplemented if b is None else self._new(self.expr + b)

    __radd__ = __add__

    def __sub__(self, other: object) -> Symbolic:
        b = self._other(other)
        return NotImplemented if b is None else self._new(self.expr - b)

    def __rsub__(self, other: object) -> Symbolic:
        b = self._other(other)
        return NotImplemented if b is None else self._new(b - self.expr)

    def __mul__(self, other: object) -> Symbolic:
        b = self._other(other)
        return NotImplemented if b is None else self._new(self.expr * b)

    __rmul__ = __mul__

    def __truediv__(self, other: object) -> Symbolic:
        b = self._other(other)
        return NotImplemented if b is None else self._new(self.expr / b)

    def __rtruediv__(self, other: object) -> Symbolic:
        b = self._other(other)
        return NotImplemented if b is None else self._new(b / self.expr)

    def __pow__(self, other: object) -> Symbolic:
        b = self._other(other)
        return NotImplemented if b is None else self._new(self.expr**b)

    def __neg__(self) -> Symbolic:
        return self._new(-self.expr)

    def __pos__(self) -> Symbolic:
        return self

    def __abs__(self) -> Symbolic:
        return self._new(sp.Abs(self.expr))

    def sin(self) -> Symbolic:
        return self._new(sp.sin(self.expr))

    def cos(self) -> Symbolic:
        return self._new(sp.cos(self.expr))

    def tan(self) -> Symbolic:
        return self._new(sp.tan(self.expr))

    def exp(self) -> Symbolic:
        return self._new(sp.exp(self.expr))

    def expm1(self) -> Symbolic:
        return self._new(sp.exp(self.expr) - 1)

    def log(self) -> Symbolic:
        return self._new(sp.log(self.expr))

    def log1p(self) -> Symbolic:
        return self._new(sp.log(1 + self.expr))

    def sqrt(self) -> Symbolic:
        return self._new(sp.sqrt(self.expr))

    def tanh(self) -> Symbolic:
        return self._new(sp.tanh(self.expr))

    def sinh(self) -> Symbolic:
        return self._new(sp.sinh(self.expr))

    def cosh(self) -> Symbolic:
        return self._new(sp.cosh(self.expr))

    def arctan(self) -> Symbolic:
        return self._new(sp.atan(self.expr))

    def arcsin(self) -> Symbolic:
        return self._new(sp.asin(self.expr))

    def arccos(self) -> Symbolic:
        return self._new(sp.acos(self.expr))

    def arctan2(self, other: object) -> Symbolic:
        b = self._other(other)
        return NotImplemented if b is None else self._new(sp.atan2(self.expr, b))

    # -- comparisons, decided on the whole domain ------------------------------------------

    def _decide(self, relation: Any) -> bool:
        if relation is sp.true:
            return True
        if relation is sp.false:
            return False
        if self.domain is None:
            raise Undecided(f"{relation} with no domain to decide it on")
        symbol, where = self.domain
        if not relation.free_symbols <= {symbol}:
            raise Undecided(f"{relation} depends on more than {symbol}")
        holds = sp.solveset(relation, symbol, where)
        if holds == sp.S.EmptySet:
            return False
        if where.is_subset(holds):
            return True
        raise Undecided(f"{relation} holds on part of {where} only")

    def _compare(self, other: object, relation: Any) -> bool:
        b = self._other(other)
        if b is None:
            raise TypeError(f"cannot compare an expression with {type(other).__name__}")
        return self._decide(relation(self.expr, b))

    def __lt__(self, other: object) -> bool:
        return self._compare(other, sp.Lt)

    def __le__(self, other: object) -> bool:
        return self._compare(other, sp.Le)

    def __gt__(self, other: object) -> bool:
        return self._compare(other, sp.Gt)

    def __ge__(self, other: object) -> bool:
        return self._compare(other, sp.Ge)

    def __eq__(self, other: object) -> bool:
        if other is self:
            return True  # one expression: equal to itself at every point
        return self._compare(other, sp.Eq)

    def __ne__(self, other: object) -> bool:
        return not self.__eq__(other)

    def __bool__(self) -> bool:
        return self != 0


def expression(value: object) -> sp.Expr:
    """The sympy expression of a value a function returned (a :class:`Symbolic` or a number).

    Raises
    ------
    TypeError
        For anything else (an ``inf`` of a branch, say, is a float, not a number here).
    """
    lifted = exact(value)
    if lifted is None or (isinstance(value, float) and not sp.Float(value).is_finite):
        raise TypeError(f"not an expression: {value!r}")
    return lifted


def trig_variables(angles: Sequence[sp.Symbol]) -> list[tuple[sp.Symbol, sp.Symbol]]:
    """The variables ``(s_q, c_q)`` standing for ``sin q`` and ``cos q`` of each angle."""
    return [(sp.Symbol(f"s_{q}"), sp.Symbol(f"c_{q}")) for q in angles]


def reduced_fraction(expr: sp.Expr, angles: Sequence[sp.Symbol]) -> tuple[sp.Expr, sp.Expr]:
    """``(numerator, denominator)`` of ``expr`` in the variables of :func:`trig_variables`, each
    reduced modulo ``s^2 + c^2 - 1``: ``expr`` is defined where the denominator is not 0.

    Raises
    ------
    ValueError
        If an angle remains outside a sine or cosine (the expression is not of that form).
    """
    numerator, denominator, _ = _reduction(expr, angles)
    return numerator, denominator


def _reduction(
    expr: sp.Expr, angles: Sequence[sp.Symbol]
) -> tuple[sp.Expr, sp.Expr, list[tuple[sp.Symbol, sp.Symbol]]]:
    variables = trig_variables(angles)
    substitution: dict[Any, Any] = {}
    for q, (s, c) in zip(angles, variables, strict=True):
        substitution[sp.sin(q)] = s
        substitution[sp.cos(q)] = c
    polynomial = sp.expand_trig(expr).xreplace(substitution)
    if polynomial.has(*angles):
        raise ValueError("an angle remains outside a sine or cosine")
    numerator, denominator = sp.fraction(sp.together(polynomial))
    trig = [v for pair in variables for v in pair]
    others = (numerator.free_symbols | denominator.free_symbols) - set(trig)
    generators = [*trig, *sorted(others, key=str)]
    basis = sp.groebner([s**2 + c**2 - 1 for s, c in variables], *generators, order="grevlex")
    remainder = basis.reduce(sp.expand(numerator))[1]
    return remainder, basis.reduce(sp.expand(denominator))[1], variables


def reduced(expr: sp.Expr, angles: Sequence[sp.Symbol]) -> sp.Expr:
    """``expr``, a rational function of sines and cosines of sums of ``angles``, as a rational
    function of the variables of :func:`trig_variables`: numerator and denominator reduced
    modulo ``s^2 + c^2 - 1`` and common factors cancelled. Equal to ``expr`` wherever both are
    defined.

    Raises
    ------
    ValueError
        If an angle remains outside a sine or cosine (the expression is not of that form).
    """
    numerator, denominator, _ = _reduction(expr, angles)
    out: sp.Expr = sp.factor(sp.cancel(numerator / denominator))
    return out


def vanishes(expr: sp.Expr, angles: Sequence[sp.Symbol]) -> tuple[bool, sp.Expr]:
    """Whether ``expr`` is identically zero, and the denominator where it may not be defined.

    ``expr`` is a rational function of the other symbols and of sines and cosines of sums of
    ``angles``. Returns ``(zero, denominator)``: the denominator reduced modulo
    ``sin^2 + cos^2 = 1``, in ``sin q`` and ``cos q`` again.

    Raises
    ------
    ValueError
        If an angle remains outside a sine or cosine (the expression is not of that form).
    """
    numerator, denominator, variables = _reduction(expr, angles)
    back = {s: sp.sin(q) for q, (s, _) in zip(angles, variables, strict=True)}
    back |= {c: sp.cos(q) for q, (_, c) in zip(angles, variables, strict=True)}
    return bool(numerator == 0), sp.factor(denominator).xreplace(back)


def where_nonzero(denominators: Sequence[sp.Expr]) -> str:
    """``wherever each of a, b is nonzero``: the distinct factors of ``denominators``."""
    factors: set[str] = set()
    for d in denominators:
        for factor, _ in sp.factor_list(d)[1]:
            factors.add(str(factor))
    if not factors:
        return "everywhere"
    return f"wherever each of {', '.join(sorted(factors))} is nonzero"


def evaluate_expression(expr: sp.Expr, values: dict[sp.Symbol, Any]) -> Any:
    """``expr`` with its symbols given ``values`` (balls, jets), by its own operations.

    Rational numbers become ``arb`` quotients of their integers, so that nothing is rounded to
    a double on the way; only ``+``, ``*``, integer and half-integer powers, ``Abs`` and the
    functions below are known.

    Raises
    ------
    TypeError
        For an operation not known here.
    """
    from flint import arb

    def walk(e: Any) -> Any:
        if e in values:
            return values[e]
        if isinstance(e, sp.Integer):
            return arb(int(e))
        if isinstance(e, sp.Rational):
            return arb(int(e.p)) / arb(int(e.q))
        if isinstance(e, sp.Add):
            terms = [walk(a) for a in e.args]
            total = terms[0]
            for t in terms[1:]:
                total = total + t
            return total
        if isinstance(e, sp.Mul):
            factors = [walk(a) for a in e.args]
            product = factors[0]
            for f in factors[1:]:
                product = product * f
            return product
        if isinstance(e, sp.Pow) and isinstance(e.exp, sp.Integer):
            base, n = walk(e.base), int(e.exp)
            return 1 / power(base, -n) if n < 0 else power(base, n)
        if isinstance(e, sp.Pow) and isinstance(e.exp, sp.Rational) and e.exp.q == 2:
            root, n = walk(e.base).sqrt(), int(e.exp.p)
            return 1 / power(root, -n) if n < 0 else power(root, n)
        if isinstance(e, sp.Abs):
            return abs(walk(e.args[0]))
        method = _FUNCTIONS.get(e.func)
        if method is not None:
            return getattr(walk(e.args[0]), method)()
        raise TypeError(f"cannot evaluate {e} in balls")

    return walk(expr)


_FUNCTIONS: dict[Any, str] = {sp.sin: "sin", sp.cos: "cos", sp.exp: "exp", sp.log: "log"}
