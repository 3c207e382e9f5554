"""``controller/``'s equations as straight-line ball arithmetic, traced once per branch.

A validated integrator evaluates the closed loop thousands of times on balls (Arb, through
python-flint: every operation rounded outward by the library). Run through numpy's object
arrays, ``controller/``'s code spends most of its time in numpy's machinery, not in Arb. A
:class:`Tape` runs a function of ``controller/`` once on tracer values instead and records
every operation it applies to them, in its order, with the doubles it combines them with
(the scenario's parameters and the products of them that ``controller/`` forms in double
precision): the same arithmetic, replayed as generated Python code on Arb balls, with their
derivatives by forward differentiation where asked. It is a record of ``controller/``'s code,
not another implementation of the paper: a change there is a change here at the next trace.

``controller/`` branches on values where the paper's equations are piecewise: ``z > 0`` picks
the active limit (14), ``|xi| < 1`` the barrier's domain, ``np.maximum`` and ``np.min`` their
operands. Tracing records the first comparison whose outcome it does not know and stops; the
paths are traced again, lazily, for each outcome the evaluation meets. On a ball a
comparison is decided when every point of the ball decides it the same way; when it is not,
both outcomes are followed, and the results of every path reached are returned (their union
encloses the function on the ball: each point of the ball takes one of the paths, and the
formulas of a path, evaluated on the whole ball, enclose their values there). Paths whose
operations are the same from where their decisions part, with the same constants on the same
values, are one formula: evaluated once, and smooth across the comparison (``z_i > 0`` picking
``k_b`` or ``k_a`` where the two limits are the same constant). A comparison
is made once per value and operand on a path: ``z_i > 0`` asked again gives the same answer.

A traced function that converts a value to a double (``float(t)``) or branches on it with an
``if`` refuses to be traced (``TypeError``): what it computes from a double is no function of
the ball.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

#: Paths one evaluation may follow: a ball so wide that more comparisons than this are
#: undecided encloses nothing useful.
MAX_PATHS = 256

_Op = tuple[str, int, Any]
#: A comparison: its operator, the left value's index and the right one's (an index, or a
#: constant as ``("c", value)``).
_Test = tuple[str, int, Any]


class _Stop(Exception):
    """Tracing met a comparison whose outcome the path does not fix."""


def _number(value: object) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)


class Traced:
    """A value of a function being traced: what is done to it is recorded on its trace."""

    __slots__ = ("_id", "_trace")

    def __init__(self, trace: _Trace, index: int) -> None:
        self._trace, self._id = trace, index

    def __add__(self, other: object) -> Any:
        return self._trace.binary("add", self, other)

    __radd__ = __add__

    def __sub__(self, other: object) -> Any:
        return self._trace.binary("sub", self, other)

    def __rsub__(self, other: object) -> Any:
        return self._trace.binary("rsub", self, other)

    def __mul__(self, other: object) -> Any:
        return self._trace.binary("mul", self, other)

    __rmul__ = __mul__

    def __truediv__(self, other: object) -> Any:
        return self._trace.binary("div", self, other)

    def __rtruediv__(self, other: object) -> Any:
        return self._trace.binary("rdiv", self, other)

    def __pow__(self, power: object) -> Any:
        if not (_number(power) and float(power).is_integer() and float(power) >= 1):  # type: ignore[arg-type]
            return NotImplemented
        return self._trace.unary("pow", self, int(power))  # type: ignore[call-overload]

    def __neg__(self) -> Traced:
        return self._trace.unary("neg", self)

    def __pos__(self) -> Traced:
        return self

    def __abs__(self) -> Traced:
        return self._trace.unary("abs", self)

    def arctan2(self, other: object) -> Any:
        return self._trace.binary("atan2", self, other)

    def sin(self) -> Traced:
        return self._trace.unary("sin", self)

    def cos(self) -> Traced:
        return self._trace.unary("cos", self)

    def tan(self) -> Traced:
        return self._trace.unary("tan", self)

    def sqrt(self) -> Traced:
        return self._trace.unary("sqrt", self)

    def exp(self) -> Traced:
        return self._trace.unary("exp", self)

    def log(self) -> Traced:
        return self._trace.unary("log", self)

    def log1p(self) -> Traced:
        return self._trace.unary("log1p", self)

    def tanh(self) -> Traced:
        return self._trace.unary("tanh", self)

    def cosh(self) -> Traced:
        return self._trace.unary("cosh", self)

    def sinh(self) -> Traced:
        return self._trace.unary("sinh", self)

    def arccos(self) -> Traced:
        return self._trace.unary("acos", self)

    def arcsin(self) -> Traced:
        return self._trace.unary("asin", self)

    def arctan(self) -> Traced:
        return self._trace.unary("atan", self)

    def __gt__(self, other: object) -> Any:
        return self._trace.compare("gt", self, other)

    def __ge__(self, other: object) -> Any:
        return self._trace.compare("ge", self, other)

    def __lt__(self, other: object) -> Any:
        return self._trace.compare("lt", self, other)

    def __le__(self, other: object) -> Any:
        return self._trace.compare("le", self, other)

    def __eq__(self, other: object) -> Any:
        return self._trace.compare("eq", self, other)

    def __ne__(self, other: object) -> Any:
        return self._trace.compare("ne", self, other)

    __hash__ = None  # type: ignore[assignment]

    def __bool__(self) -> bool:
        raise TypeError("the traced code branches on a value with `if`: no function of a ball")

    def __float__(self) -> float:
        raise TypeError("the traced code converts a value to a double: no function of a ball")

    def __index__(self) -> int:
        raise TypeError("the traced code converts a value to an integer: no function of a ball")


@dataclass
class _Trace:
    """One run of a traced function along the path that ``decisions`` fix."""

    inputs: int
    decisions: tuple[bool, ...]
    ops: list[_Op] = field(default_factory=list)
    made: dict[_Test, bool] = field(default_factory=dict)
    test: _Test | None = None

    def _push(self, op: _Op) -> Traced:
        self.ops.append(op)
        return Traced(self, self.inputs + len(self.ops) - 1)

    def _operand(self, value: object) -> Any:
        if isinstance(value, Traced):
            if value._trace is not self:
                raise TypeError("a value of another trace")
            return value._id
        if _number(value):
            return ("c", value.item() if isinstance(value, np.generic) else value)
        return None

    def binary(self, code: str, value: Traced, other: object) -> Any:
        operand = self._operand(other)
        if operand is None:
            return NotImplemented
        if isinstance(operand, tuple):
            code += "_c"
        elif code in ("rsub", "rdiv"):  # both traced: the forward operator, operands swapped
            return self._push((code[1:], operand, value._id))
        return self._push((code, value._id, operand))

    def unary(self, code: str, value: Traced, parameter: Any = None) -> Traced:
        return self._push((code, value._id, parameter))

    def compare(self, code: str, value: Traced, other: object) -> Any:
        operand = self._operand(other)
        if operand is None:
            return NotImplemented
        test = (code, value._id, operand)
        if test not in self.made:
            if len(self.made) == len(self.decisions):
                self.test = test
                raise _Stop
            self.made[test] = self.decisions[len(self.made)]
        return self.made[test]


#: The operations of two values; every other one is of one value, or of a value and a constant.
_BINARY = frozenset({"add", "sub", "mul", "div", "atan2"})
#: ``d(result) = w d(x)`` for the operations of one value (and a constant ``y``): ``w``, with
#: ``v`` the result.
_WEIGHT = {
    "add_c": "1",
    "sub_c": "1",
    "rsub_c": "-1",
    "mul_c": "{y}",
    "div_c": "1 / {y}",
    "rdiv_c": "-v / {x}",
    "neg": "-1",
    "abs": "sign({x})",
    "sin": "{x}.cos()",
    "cos": "-{x}.sin()",
    "tan": "1 + v * v",
    "sqrt": "0.5 / v",
    "exp": "v",
    "log": "1 / {x}",
    "log1p": "1 / (1 + {x})",
    "tanh": "1 - v * v",
    "cosh": "{x}.sinh()",
    "sinh": "{x}.cosh()",
    "acos": "-1 / (1 - {x} * {x}).sqrt()",
    "asin": "1 / (1 - {x} * {x}).sqrt()",
    "atan": "1 / (1 + {x} * {x})",
    "atan2_c": "{y} / ({y} * {y} + {x} * {x})",
}
#: The value of each operation.
_VALUE = {
    "add": "{x} + {y}",
    "sub": "{x} - {y}",
    "mul": "{x} * {y}",
    "div": "{x} / {y}",
    "atan2": "atan2({x}, {y})",
    "add_c": "{x} + {y}",
    "sub_c": "{x} - {y}",
    "rsub_c": "{y} - {x}",
    "mul_c": "{x} * {y}",
    "div_c": "{x} / {y}",
    "rdiv_c": "{y} / {x}",
    "atan2_c": "atan2({x}, {y})",
    "pow": "{power}",
    "neg": "-{x}",
    "abs": "absolute({x})",
    "log1p": "log1p({x})",
    "tanh": "tanh({x})",
    "cosh": "cosh({x})",
    "sinh": "sinh({x})",
}
#: The gradient's entry ``k`` of the operations of two values (``w`` set before, for two).
_PAIR = {
    "add": "g[{a}][{k}] + g[{b}][{k}]",
    "sub": "g[{a}][{k}] - g[{b}][{k}]",
    "mul": "g[{a}][{k}] * {y} + {x} * g[{b}][{k}]",
    "div": "(g[{a}][{k}] - v * g[{b}][{k}]) * w",
    "atan2": "({y} * g[{a}][{k}] - {x} * g[{b}][{k}]) * w",
}
_PAIR_WEIGHT = {"div": "1 / {y}", "atan2": "1 / ({x} * {x} + {y} * {y})"}


def _lines(op: _Op, constants: list[Any], size: int | None) -> list[str]:
    """Generated code that appends the value of ``op`` to ``e`` (and its gradient to ``g``).

    ``size`` is the gradient's length; ``None`` for values alone.
    """
    code, a, b = op
    names = {"x": f"e[{a}]", "a": a, "b": b}
    if code == "pow":  # a product: Arb's power of a ball that holds 0 is nan
        names["power"] = " * ".join([f"e[{a}]"] * b)
    if isinstance(b, tuple):
        constants.append(b[1])
        names["y"] = f"c[{len(constants) - 1}]"
    elif code in _BINARY:
        names["y"] = f"e[{b}]"
    value = _VALUE.get(code, "{x}." + code + "()").format(**names)
    lines = [f"v = {value}", "e.append(v)"]
    if size is None:
        return lines
    if code in _BINARY:
        if code in _PAIR_WEIGHT:
            lines.insert(0, "w = " + _PAIR_WEIGHT[code].format(**names))
        terms = [_PAIR[code].format(**names, k=k) for k in range(size)]
    else:
        power = " * ".join([str(b), *[names["x"]] * (b - 1)]) if code == "pow" else ""
        weight = power if code == "pow" else _WEIGHT[code].format(**names)
        lines.insert(1, f"w = {weight}")
        terms = [f"w * g[{a}][{k}]" for k in range(size)]
    lines.append(f"g.append(({', '.join(terms)},))")
    return lines


def _compile(ops: list[_Op], size: int, arb: Any) -> tuple[Any, Any]:
    """Generated functions that append the values (and gradients) of ``ops`` to ``e`` (``g``)."""
    compiled = []
    for gradient in (None, size):
        constants: list[Any] = []
        body = [line for op in ops for line in _lines(op, constants, gradient)]
        head = "def run(e):" if gradient is None else "def run(e, g):"
        text = "\n    ".join([head, "c = C", *body, "return None"])
        namespace: dict[str, Any] = {**_HELPERS, "C": [arb(v) for v in constants]}
        exec(compile(text, "<tape>", "exec"), namespace)
        compiled.append(namespace["run"])
    return compiled[0], compiled[1]


def _unknown_beyond(constant: Any) -> Any:
    """A series whose constant term is ``constant`` and whose other terms are unbounded.

    What ``|x|`` (or its slope) is on a series whose constant term holds 0: the constant
    term is right, which a comparison reads; a value computed from it has unbounded terms too,
    so an output that depends on it is not finite, and :meth:`Tape.series` says it is a kink.
    """
    import flint

    unknown = flint.arb(0, math.inf)
    return flint.arb_series([constant, *[unknown] * (flint.ctx.cap - 1)])


def _sign(x: Any) -> Any:
    """``d|x|/dx`` on a ball: its sign, or ``[-1, 1]`` where it holds 0 (``|x|`` is 1-Lipschitz).

    On a series, the sign of its constant term; where that holds 0, ``[-1, 1]`` with unbounded
    further terms (:func:`_unknown_beyond`).
    """
    import flint

    if _series(x):
        if x[0] > 0:
            return flint.arb(1)
        if x[0] < 0:
            return flint.arb(-1)
        return _unknown_beyond(flint.arb(0, 1))
    if x > 0:
        return flint.arb(1)
    if x < 0:
        return flint.arb(-1)
    return flint.arb(0, 1)


class Kink(ArithmeticError):
    """The traced function is not smooth on the balls given as power series.

    Their constant terms do not decide one of its comparisons, or hold 0 where it takes
    ``|x|``.
    """


def _series(x: Any) -> bool:
    import flint

    return isinstance(x, flint.arb_series)


def _absolute(x: Any) -> Any:
    if not _series(x):
        return abs(x)
    if x[0] > 0:
        return x
    if x[0] < 0:
        return -x
    return _unknown_beyond(abs(x[0]))


def _log1p(x: Any) -> Any:
    return (1 + x).log() if _series(x) else x.log1p()


def _tanh(x: Any) -> Any:
    if not _series(x):
        return x.tanh()
    e = (2 * x).exp()
    return (e - 1) / (e + 1)


def _cosh(x: Any) -> Any:
    return ((x.exp() + (-x).exp()) / 2) if _series(x) else x.cosh()


def _sinh(x: Any) -> Any:
    return ((x.exp() - (-x).exp()) / 2) if _series(x) else x.sinh()


def _atan2(y: Any, x: Any) -> Any:
    import flint

    if not (_series(y) or _series(x)):
        return flint.arb.atan2(y, x)
    y, x = (v if _series(v) else flint.arb_series([v]) for v in (y, x))
    slope = (x * y.derivative() - y * x.derivative()) / (x * x + y * y)
    return slope.integral() + flint.arb.atan2(y[0], x[0])


_HELPERS: dict[str, Any] = {
    "sign": _sign,
    "absolute": _absolute,
    "log1p": _log1p,
    "tanh": _tanh,
    "cosh": _cosh,
    "sinh": _sinh,
    "atan2": _atan2,
}


def _ball(value: Any) -> Any:
    """A ball, or a series' constant term."""
    return value[0] if _series(value) else value


def _decide(test: _Test, e: list[Any], arb: Any) -> bool | None:
    """The outcome of ``test`` on the balls ``e`` (series: on their constant terms); ``None``
    if they do not decide it."""
    code, a, b = test
    x = _ball(e[a])
    if b == a and code in ("eq", "ne"):  # x != x: the test for nan
        return bool(x.is_nan()) == (code == "ne")
    y = arb(b[1]) if isinstance(b, tuple) else _ball(e[b])
    yes, no = {
        "gt": (x > y, x <= y),
        "ge": (x >= y, x < y),
        "lt": (x < y, x >= y),
        "le": (x <= y, x > y),
        "eq": (x == y, x != y),
        "ne": (x != y, x == y),
    }[code]
    return True if yes else False if no else None


@dataclass
class _Path:
    """One path of a traced function: its operations from where its parent's stopped.

    ``full`` holds every operation from the start; the path ends at a comparison (``test``)
    whose outcome picks a child, or with its ``outputs``.
    """

    full: list[_Op]
    ops: list[_Op]
    test: _Test | None
    outputs: list[Any] | None
    values: Callable[[list[Any]], None]
    jets: Callable[[list[Any], list[Any]], None]
    #: The formula of each value, inputs first (:meth:`Tape._formulas`), and what the path
    #: does in those terms: its operations' formulas, its comparison and its outputs.
    formulas: list[int] = field(default_factory=list)
    signature: tuple[Any, ...] = ()
    children: dict[bool, _Path] = field(default_factory=dict)


class Tape:
    """A function of ``controller/`` recorded once per branch, evaluated on Arb balls.

    Parameters
    ----------
    function
        Maps a list of ``inputs`` values to a sequence of outputs, with ``controller/``'s
        code; the outputs are values of the trace or numbers.
    inputs
        How many values it takes.

    Raises
    ------
    TypeError
        If the function converts a value to a double or branches on one with ``if``.
    """

    def __init__(self, function: Callable[[list[Any]], Sequence[Any]], inputs: int) -> None:
        import flint

        self._function, self._inputs, self._arb = function, inputs, flint.arb
        self._unit = [tuple(flint.arb(int(i == k)) for k in range(inputs)) for i in range(inputs)]
        self._formula_ids: dict[tuple[Any, ...], int] = {}
        self._root = self._trace((), None)

    @property
    def paths(self) -> int:
        """How many paths have been traced so far."""
        count, stack = 0, [self._root]
        while stack:
            path = stack.pop()
            count += 1
            stack.extend(path.children.values())
        return count

    def _trace(self, decisions: tuple[bool, ...], parent: _Path | None) -> _Path:
        trace = _Trace(self._inputs, decisions)
        outputs: list[Any] | None = None
        try:
            with np.errstate(all="ignore"):
                results = list(self._function([Traced(trace, i) for i in range(self._inputs)]))
            outputs = [trace._operand(r) for r in results]
        except _Stop:
            pass
        if outputs is not None and any(o is None for o in outputs):
            raise TypeError(f"a traced function returned {results!r}: values or numbers only")
        start = 0 if parent is None else len(parent.full)
        if parent is not None and trace.ops[:start] != parent.full:
            raise RuntimeError("the traced function did not repeat its operations")
        ops = trace.ops[start:]
        values, jets = _compile(ops, self._inputs, self._arb)
        before = list(range(self._inputs)) if parent is None else parent.formulas
        formulas = self._formulas(before, ops)
        signature = (
            tuple(formulas[len(before) :]),
            None if trace.test is None else self._canonical(trace.test, formulas, True),
            None if outputs is None else tuple(self._operand_formula(o, formulas) for o in outputs),
        )
        return _Path(trace.ops, ops, trace.test, outputs, values, jets, formulas, signature)

    def _formulas(self, before: list[int], ops: list[_Op]) -> list[int]:
        """``before`` extended by a number per operation of ``ops``, the same number for the
        same operation applied to values of the same numbers (with the same constant): values
        of the same number are the same function of the inputs (inputs ``i`` are ``i``)."""
        formulas = list(before)
        for op in ops:
            key = self._canonical(op, formulas, op[0] in _BINARY)
            formulas.append(
                self._formula_ids.setdefault(key, self._inputs + len(self._formula_ids))
            )
        return formulas

    @staticmethod
    def _operand_formula(operand: Any, formulas: list[int]) -> Any:
        """A value's formula number, or a constant as its type and exact digits."""
        if isinstance(operand, tuple):  # a constant: -0.0 and 0.0 stay apart
            return ("c", type(operand[1]).__name__, repr(operand[1]))
        return formulas[operand]

    def _canonical(self, item: tuple[str, int, Any], formulas: list[int], pair: bool) -> Any:
        """An operation or comparison with its values replaced by their formulas' numbers;
        ``pair`` says its second operand is a value (else a constant or a parameter)."""
        code, a, b = item
        second = self._operand_formula(b, formulas) if pair or isinstance(b, tuple) else b
        return (code, formulas[a], second)

    def values(self, inputs: Sequence[Any]) -> list[list[Any]]:
        """The outputs on the balls ``inputs``, one list per formula the balls reach.

        Paths whose operations are the same from where their decisions part (an undecided
        comparison whose outcomes pick equal constants, say) are one formula, evaluated once.

        Raises
        ------
        ValueError
            If the balls reach more than :data:`MAX_PATHS` paths.
        """
        out: list[Any] = []
        self._walk([self._root], list(inputs), None, [()], out)
        return out

    def jets(self, inputs: Sequence[Any]) -> list[tuple[list[Any], list[tuple[Any, ...]]]]:
        """The outputs and their gradients with respect to the inputs, one pair per path.

        Each gradient is a tuple of balls, one per input; see :meth:`values`.
        """
        out: list[Any] = []
        self._walk([self._root], list(inputs), list(self._unit), [()], out)
        return out

    def series(self, inputs: Sequence[Any]) -> list[Any]:
        """The outputs on truncated power series of balls (python-flint's ``arb_series``).

        The function must be smooth where the series' constant terms lie: one formula for
        every point of them (one path, or paths that apply the same operations).

        Raises
        ------
        Kink
            If their constant terms do not decide a comparison whose outcomes lead to
            different operations, or hold 0 where it takes ``|x|``.
        """
        out: list[Any] = []
        self._walk([self._root], list(inputs), None, [()], out, series=True)
        first: list[Any] = out[0]
        _smooth(first)
        return first

    def series_jets(self, inputs: Sequence[Any]) -> tuple[list[Any], list[tuple[Any, ...]]]:
        """The outputs and their gradients on truncated power series (see :meth:`series`).

        Raises
        ------
        Kink
            As :meth:`series`.
        """
        out: list[Any] = []
        self._walk([self._root], list(inputs), list(self._unit), [()], out, series=True)
        first: tuple[list[Any], list[tuple[Any, ...]]] = out[0]
        _smooth([*first[0], *(d for gradient in first[1] for d in gradient)])
        return first

    def _walk(
        self,
        group: list[_Path],
        e: list[Any],
        g: list[Any] | None,
        decisions: list[tuple[bool, ...]],
        out: list[Any],
        series: bool = False,
    ) -> None:
        """Evaluate ``group``, paths that apply the same operations to the same values (so
        one is evaluated for all), and the paths below it that the balls ``e`` reach."""
        path = group[0]
        if g is None:
            path.values(e)
        else:
            path.jets(e, g)
        if path.test is None:
            assert path.outputs is not None
            out.append(self._outputs(path.outputs, e, g))
            return
        outcome = _decide(path.test, e, self._arb)
        choices = (False, True) if outcome is None else (outcome,)
        reached = [
            (self._child(member, made, choice), (*made, choice))
            for member, made in zip(group, decisions, strict=True)
            for choice in choices
        ]
        if len(reached) + len(out) > MAX_PATHS:
            raise ValueError(f"the balls reach more than {MAX_PATHS} paths")
        classes: list[list[tuple[_Path, tuple[bool, ...]]]] = []
        for child in reached:
            same = next((c for c in classes if self._same(c[0][0], child[0])), None)
            if same is None:
                classes.append([child])
            else:
                same.append(child)
        if series and len(classes) > 1:
            raise Kink(f"the constant terms do not decide {path.test}")
        for i, members in enumerate(classes):
            last = i == len(classes) - 1
            here, gradients = (e, g) if last else (list(e), None if g is None else list(g))
            children, made = [m[0] for m in members], [m[1] for m in members]
            self._walk(children, here, gradients, made, out, series)

    def _child(self, path: _Path, decisions: tuple[bool, ...], choice: bool) -> _Path:
        """``path``'s child for the outcome ``choice`` of its comparison, traced if new."""
        if choice not in path.children:
            path.children[choice] = self._trace((*decisions, choice), path)
        return path.children[choice]

    @staticmethod
    def _same(one: _Path, other: _Path) -> bool:
        """Whether two paths whose values so far are the same functions apply the same
        operations next, with the same constants, to the same functions, and end alike: then
        every point that takes either takes one formula."""
        return one is other or one.signature == other.signature

    def _outputs(self, outputs: list[Any], e: list[Any], g: list[Any] | None) -> Any:
        arb = self._arb
        values = [arb(o[1]) if isinstance(o, tuple) else e[o] for o in outputs]
        if g is None:
            return values
        zero = (arb(0),) * self._inputs
        return values, [zero if isinstance(o, tuple) else g[o] for o in outputs]


def _smooth(outputs: Sequence[Any]) -> None:
    """Raise :class:`Kink` unless every term of every output series is finite.

    An unbounded term comes from ``|x|`` of a series whose constant term holds 0
    (:func:`_unknown_beyond`), or from a division by one: either way the function has no
    bounded Taylor coefficients on the balls.
    """
    import flint

    for value in outputs:
        terms = [value[k] for k in range(flint.ctx.cap)] if _series(value) else [value]
        if not all(term.is_finite() for term in terms):
            raise Kink("an output's series has an unbounded term: |x| at its kink, or a pole")


def union(results: Sequence[Sequence[Any]]) -> list[Any]:
    """The balls that hold each output of every path (:meth:`Tape.values`' results)."""
    out = list(results[0])
    for more in results[1:]:
        out = [a.union(b) for a, b in zip(out, more, strict=True)]
    return out
