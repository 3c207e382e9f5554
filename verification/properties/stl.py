"""Requirements in Signal Temporal Logic: parsed by RTAMT, monitored over a trace's arrays.

A requirement is a name and an STL formula over the trace's signals (:data:`TRACE_SIGNALS`), given
as ``NAME: FORMULA`` (``check --require``) or in a TOML file (``check --requirements``,
:func:`load_file`). Each becomes a trace property of the check: Hypothesis targets its
robustness, a negative robustness is a violation, shrunk, re-checked on the independent
integrator and on ``controller/``'s signals, recorded with the formula and its robustness, and
counted in the i.i.d. phase, as a built-in property is.

**Parsing** is RTAMT's (0.4.x, the maintained STL library of the Austrian Institute of
Technology): its grammar, its syntax errors with their line and column. The harness adds what
RTAMT leaves to run time: a signal the trace does not have, and time bounds that are negative,
reversed or past the horizon, each refused with its column before any simulation
(:class:`RequirementError`, exit 2).

**Semantics: discrete time over the accepted steps.** The robustness of a formula at step
``k`` is that of RTAMT's discrete-time offline monitor, with windows measured in the trace's
own time stamps rather than in a fixed sampling period: ``always[a:b] phi`` at ``t_k`` is the
least robustness of ``phi`` at the steps with ``t_j`` in ``[t_k + a, t_k + b]``, truncated at
the end of the trace (an empty window past it gives ``+inf``, ``-inf`` for ``eventually``, as
RTAMT's does). On a uniformly sampled trace the two are the same function, which
``tests/verification/test_stl.py`` checks against RTAMT itself. The integrator's steps are
not uniform, and RTAMT's discrete-time monitor counts samples, not seconds; its dense-time
monitor interpolates linearly between samples, which the integrator's solution is not either.

**Cost.** The formula is compiled once into a tree of numpy operations; each temporal operator
is a suffix or prefix minimum (unbounded) or a range-minimum query over a sparse table (bounded,
``O(n log n)``). What that costs against RTAMT's monitors and the simulation, as ``nox -s
bench`` measures it: docs/how-to/stl.md.

**Between steps.** The robustness is that of the accepted steps, the samples the built-in
``barrier`` and ``constraint`` judge too; what the solution does inside a step is not seen. A
bounded window with no step inside it takes the two steps around it. A violation is confirmed
only on the independent integrator's own steps, so one that exists between one integrator's
steps alone is not confirmed by chance. Formulas with ``until``, ``since``, ``next``,
``previous``, ``rise`` or ``fall`` are refused: the monitor does not evaluate them.
"""

from __future__ import annotations

import logging
import math
import re
import tomllib
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from controller import ScenarioError
from verification import catalog
from verification.catalog import Property

Array = NDArray[np.float64]

#: The pairs of the trace's signals, one column per axis: ``x1``, ``x2``, ...
PAIRS = (
    *("q", "qdot", "x", "xdot", "xd", "z", "xi", "ka", "kb", "kc"),
    *("alpha", "v", "g", "tau", "theta_hat", "gap", "room"),
)
#: Every signal a formula may name: the time, each pair's two axes, and the energies.
TRACE_SIGNALS = ("t", *(f"{name}{i}" for name in PAIRS for i in (1, 2)), "V1", "V2")
#: A requirement's name: a word, as a property's name is.
NAME = re.compile(r"[A-Za-z][A-Za-z0-9_-]*")
#: The operators the monitor does not evaluate, by RTAMT's node class.
UNSUPPORTED = {
    "Until": "until",
    "TimedUntil": "until",
    "Since": "since",
    "TimedSince": "since",
    "Unless": "unless",
    "TimedUnless": "unless",
    "Next": "next",
    "StrongNext": "next",
    "Previous": "prev",
    "StrongPrevious": "prev",
    "Rise": "rise",
    "Fall": "fall",
}
_UNITS = {"": 1.0, "s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}


class RequirementError(ScenarioError):
    """A requirement that cannot be monitored.

    It has a syntax error, an unknown signal, or bad bounds.
    """


@dataclass(frozen=True)
class Requirement:
    """One STL requirement: its name, its formula, and where it was given.

    Where it was given is a file and line, or ``--require``. ``claim``, from a requirements file,
    adds it to the claims registry with that text.
    """

    name: str
    formula: str
    source: str = "--require"
    claim: str = ""


# -- parsing ---------------------------------------------------------------------------------


def _refuse(requirement: Requirement, detail: str) -> RequirementError:
    return RequirementError(
        "STL requirement", f"{requirement.source}: {requirement.name}: {detail}"
    )


def _column(formula: str, word: str) -> int:
    """The 1-based column of ``word``'s first occurrence as a whole word (0 if absent)."""
    found = re.search(rf"(?<![\w.]){re.escape(word)}(?![\w])", formula)
    return found.start() + 1 if found else 0


def _rtamt() -> Any:
    try:
        import rtamt
    except ImportError as error:
        raise RequirementError(
            "STL requirement",
            "STL requirements need the rtamt package (pip install 'rtamt>=0.4.10,<0.5'; it "
            f"supports Python < 3.13): {error}",
        ) from error
    return rtamt


# The tree a formula compiles to: (operator, children, parameters).
Node = tuple[str, tuple["Node", ...], tuple[Any, ...]]


def _bound(node: Any, requirement: Requirement, horizon: float | None) -> tuple[float, float]:
    keyword = type(node).__name__.removeprefix("Timed").lower()
    begin = float(node.begin) * _UNITS.get(str(node.begin_unit), math.nan)
    end = float(node.end) * _UNITS.get(str(node.end_unit), math.nan)
    where = f"{keyword}[{node.begin}{node.begin_unit}:{node.end}{node.end_unit}]"
    column = _column(requirement.formula, keyword)
    at = f"at column {column}: " if column else ""
    if not (math.isfinite(begin) and math.isfinite(end)):
        raise _refuse(requirement, f"{at}{where}: unknown time unit")
    if begin < 0 or end < begin:
        raise _refuse(requirement, f"{at}{where}: a time bound must satisfy 0 <= a <= b")
    if horizon is not None and begin > horizon:
        raise _refuse(
            requirement, f"{at}{where}: its window starts past the horizon ({horizon:g} s)"
        )
    return begin, end


def _convert(node: Any, requirement: Requirement, horizon: float | None) -> Node:
    kind = type(node).__name__
    children = node.children
    if kind in UNSUPPORTED:
        keyword = UNSUPPORTED[kind]
        column = _column(requirement.formula, keyword)
        raise _refuse(
            requirement,
            (f"at column {column}: " if column else "")
            + f"'{keyword}' is not evaluated by the harness's monitor (it evaluates always, "
            "eventually, historically, once, bounded or not, and the boolean and arithmetic "
            "operators)",
        )
    if kind == "Variable":
        name = str(node.var)
        if name not in TRACE_SIGNALS:
            column = _column(requirement.formula, name)
            raise _refuse(
                requirement,
                (f"at column {column}: " if column else "")
                + f"unknown signal {name!r}; the trace's signals: {', '.join(TRACE_SIGNALS)}",
            )
        return ("signal", (), (name,))
    if kind == "Constant":
        return ("constant", (), (float(node.val),))
    if kind == "Predicate":
        left = _convert(children[0], requirement, horizon)
        right = _convert(children[1], requirement, horizon)
        return ("predicate", (left, right), (str(node.operator),))
    arity = {
        "Abs": 1, "Sqrt": 1, "Exp": 1, "Neg": 1, "Always": 1, "Eventually": 1,
        "Historically": 1, "Once": 1, "TimedAlways": 1, "TimedEventually": 1,
        "TimedHistorically": 1, "TimedOnce": 1, "Pow": 2, "Addition": 2, "Subtraction": 2,
        "Multiplication": 2, "Division": 2, "Conjunction": 2, "Disjunction": 2, "Implies": 2,
        "Iff": 2, "Xor": 2,
    }.get(kind)  # fmt: skip
    if arity is None:
        raise _refuse(requirement, f"the operator {kind} is not evaluated by the harness's monitor")
    # RTAMT's nodes may list a child twice: the first `arity` are the operands.
    operands = tuple(_convert(child, requirement, horizon) for child in children[:arity])
    params: tuple[Any, ...] = ()
    if kind.startswith("Timed"):
        params = _bound(node, requirement, horizon)
    return (kind, operands, params)


def parse(requirement: Requirement, horizon: float | None = None) -> Node:
    """The formula's tree, checked: RTAMT's syntax, the trace's signals, the time bounds.

    Raises
    ------
    RequirementError
        Naming the requirement, where it was given, and the column of the problem.
    """
    if not NAME.fullmatch(requirement.name):
        raise _refuse(requirement, "a requirement's name is a word: letters, digits, _ and -")
    return _parsed(requirement.formula, requirement.name, requirement.source, horizon)


@lru_cache(maxsize=256)
def _parsed(formula: str, name: str, source: str, horizon: float | None) -> Node:
    requirement = Requirement(name, formula, source)
    rtamt = _rtamt()
    spec = rtamt.StlDiscreteTimeOfflineSpecification()
    for signal in TRACE_SIGNALS:
        spec.declare_var(signal, "float")
    spec.spec = formula
    logger = logging.getLogger()  # RTAMT warns of undeclared variables on the root logger
    level = logger.level
    logger.setLevel(logging.ERROR)
    try:
        spec.parse()
    except Exception as error:  # RTAMT raises its own exception, a KeyError, ...
        text = str(error).removeprefix("RTAMT Exception: ")
        found = re.match(r"(\d+):(\d+): Syntax ERROR, (.*)", text)
        if found:
            message = re.sub(r" expecting \{.*", "", found.group(3).strip())
            raise _refuse(
                requirement, f"syntax error at column {int(found.group(2)) + 1}: {message}"
            ) from None
        for word in re.findall(r"[A-Za-z_]\w*", formula):
            if word not in TRACE_SIGNALS and word not in _KEYWORDS:
                column = _column(formula, word)
                raise _refuse(
                    requirement,
                    f"at column {column}: unknown signal {word!r}; the trace's signals: "
                    f"{', '.join(TRACE_SIGNALS)}",
                ) from None
        raise _refuse(requirement, f"RTAMT cannot parse it: {text}") from None
    finally:
        logger.setLevel(level)
    return _convert(spec.ast.specs[0], requirement, horizon)


_KEYWORDS = {
    *("always", "eventually", "historically", "once", "and", "or", "not", "implies", "iff"),
    *("xor", "until", "since", "unless", "next", "prev", "rise", "fall", "abs", "sqrt", "exp"),
    *("pow", "true", "false", "s", "ms", "us", "ns", "G", "F", "H", "O", "U", "S", "X"),
}


def parse_option(text: str) -> Requirement:
    """``NAME: FORMULA``, as ``--require`` takes it.

    Raises
    ------
    RequirementError
        Without a name, or with a formula that does not parse (:func:`parse`).
    """
    name, colon, formula = text.partition(":")
    requirement = Requirement(name.strip(), formula.strip())
    if not colon or not requirement.formula:
        raise _refuse(requirement, f"expected 'NAME: FORMULA', got {text!r}")
    parse(requirement)
    return requirement


def load_file(path: Path) -> list[Requirement]:
    """The requirements of a TOML file.

    They are ``[[requirement]]`` tables with ``name``, ``formula`` and, to add it to the claims
    registry, ``claim`` (the claim's text, with its source).

    Raises
    ------
    RequirementError
        Naming the file, the table and the field, or the formula's problem.
    """
    try:
        document = tomllib.loads(path.read_text())
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as error:
        raise RequirementError("requirements file", f"{path}: {error}") from None
    tables = document.get("requirement")
    if not isinstance(tables, list) or not tables:
        raise RequirementError("requirements file", f"{path}: no [[requirement]] tables")
    lines = path.read_text().splitlines()
    starts = [n + 1 for n, line in enumerate(lines) if line.strip() == "[[requirement]]"]
    out = []
    for index, table in enumerate(tables):
        line = starts[index] if index < len(starts) else 0
        where = f"{path}:{line}"
        unknown = sorted(set(table) - {"name", "formula", "claim"})
        if unknown:
            raise RequirementError("requirements file", f"{where}: unknown field {unknown[0]!r}")
        fields = {key: table.get(key, "") for key in ("name", "formula", "claim")}
        bad = [key for key, value in fields.items() if not isinstance(value, str)]
        missing = [key for key in ("name", "formula") if not fields[key]]
        if bad or missing:
            raise RequirementError(
                "requirements file",
                f"{where}: {'field ' + repr(bad[0]) + ' must be a string' if bad else ''}"
                f"{'missing ' + repr(missing[0]) if missing and not bad else ''}",
            )
        requirement = Requirement(fields["name"], fields["formula"], where, fields["claim"])
        parse(requirement)
        out.append(requirement)
    names = [r.name for r in out]
    for name in names:
        if names.count(name) > 1:
            raise RequirementError("requirements file", f"{path}: {name!r} is named twice")
    return out


# -- monitoring ------------------------------------------------------------------------------


def signals_of(trace: Any) -> dict[str, Array]:
    """The trace's signals by the names a formula uses."""
    out: dict[str, Array] = {"t": np.asarray(trace.t, float)}
    for name in PAIRS:
        pair = np.asarray(getattr(trace, name), float)
        out[f"{name}1"], out[f"{name}2"] = pair[:, 0], pair[:, 1]
    out["V1"], out["V2"] = np.asarray(trace.V1, float), np.asarray(trace.V2, float)
    return out


class _Windows:
    """Range minima and maxima over the windows of one time-stamped trace (a sparse table)."""

    def __init__(self, t: Array) -> None:
        self.t = t
        self.slack = 4.0 * np.finfo(float).eps * max(1.0, float(np.max(np.abs(t))))

    def ranges(self, begin: float, end: float, past: bool) -> tuple[NDArray[np.intp], ...]:
        """``(lo, hi)`` per step: the steps in its window, ``hi`` exclusive.

        An empty window inside the trace takes the two steps around it; one past its end stays
        empty.
        """
        t, n = self.t, self.t.size
        if past:
            lo = np.searchsorted(t, t - end - self.slack, "left")
            hi = np.searchsorted(t, t - begin + self.slack, "right")
        else:
            lo = np.searchsorted(t, t + begin - self.slack, "left")
            hi = np.searchsorted(t, t + end + self.slack, "right")
        empty = lo >= hi
        inside = empty & (lo > 0) & (lo < n)
        lo = np.where(inside, lo - 1, lo)
        hi = np.where(inside, lo + 2, hi)
        return lo, hi

    def reduce(
        self, values: Array, lo: NDArray[np.intp], hi: NDArray[np.intp], least: bool
    ) -> Array:
        """``min`` (or ``max``) of ``values[lo:hi]`` per step; the identity where empty."""
        pick = np.minimum if least else np.maximum
        identity = np.inf if least else -np.inf
        n = values.size
        levels = [values]
        width = 1
        while 2 * width <= n:
            previous = levels[-1]
            levels.append(pick(previous[:-width], previous[width:]))
            width *= 2
        length = hi - lo
        out = np.full(n, identity)
        some = length > 0
        level = np.zeros(n, dtype=np.intp)
        level[some] = np.floor(np.log2(length[some])).astype(np.intp)
        for j in np.unique(level[some]):
            rows = some & (level == j)
            table = levels[j]
            out[rows] = pick(table[lo[rows]], table[hi[rows] - (1 << j)])
        return out


def _evaluate(node: Node, signals: Mapping[str, Array], windows: _Windows) -> Array:
    kind, operands, params = node
    n = windows.t.size
    if kind == "signal":
        return signals[params[0]]
    if kind == "constant":
        return np.full(n, params[0])
    values = [_evaluate(child, signals, windows) for child in operands]
    with np.errstate(all="ignore"):
        if kind == "predicate":
            left, right = values
            operator = params[0]
            if operator in ("<", "<="):
                return right - left
            if operator in (">", ">="):
                return left - right
            if operator == "==":
                return -np.abs(left - right)
            return np.abs(left - right)  # !=
        arithmetic: dict[str, Callable[..., Array]] = {
            "Abs": np.abs,
            "Sqrt": np.sqrt,
            "Exp": np.exp,
            "Pow": np.power,
            "Addition": np.add,
            "Subtraction": np.subtract,
            "Multiplication": np.multiply,
            "Division": np.divide,
            "Neg": np.negative,
            "Conjunction": np.minimum,
            "Disjunction": np.maximum,
            "Implies": lambda a, b: np.maximum(-a, b),
            "Iff": lambda a, b: -np.abs(a - b),
            "Xor": lambda a, b: np.abs(a - b),
        }
        if kind in arithmetic:
            out: Array = arithmetic[kind](*values)
            return out
    (body,) = values
    if kind == "Always":
        return np.minimum.accumulate(body[::-1])[::-1]
    if kind == "Eventually":
        return np.maximum.accumulate(body[::-1])[::-1]
    if kind == "Historically":
        return np.minimum.accumulate(body)
    if kind == "Once":
        return np.maximum.accumulate(body)
    past = kind in ("TimedHistorically", "TimedOnce")
    least = kind in ("TimedAlways", "TimedHistorically")
    lo, hi = windows.ranges(params[0], params[1], past)
    return windows.reduce(body, lo, hi, least)


#: The operators that take the least of their operands (or of their window), and those that
#: take the largest: where the robustness of either is decided, one operand or one step does.
_LEAST = ("Conjunction", "Always", "Historically", "TimedAlways", "TimedHistorically")
_LARGEST = ("Disjunction", "Eventually", "Once", "TimedEventually", "TimedOnce", "Implies")


def _decisive(values: Array, least: bool) -> int:
    """The index of the least (or largest) value, ``nan`` counting as the most decisive."""
    if least:
        return int(np.argmin(np.where(np.isnan(values), -np.inf, values)))
    return int(np.argmax(np.where(np.isnan(values), np.inf, values)))


def _witness(node: Node, signals: Mapping[str, Array], windows: _Windows, step: int) -> int:
    """The step at which the robustness of ``node`` at ``step`` is decided.

    The robustness of an ``and`` is that of its least operand, of an ``always`` the least of
    its body over the steps its window reaches (from ``step`` on, or up to it for a past
    operator), and so on for ``or``, ``eventually`` (largest) and ``implies`` (the larger of
    the negated premise and the conclusion); the witness follows the operand or the step that
    gives the value, down to a predicate, which is decided at its own step. Arithmetic and
    ``iff``/``xor`` combine values of one step: that step.
    """
    kind, operands, params = node
    if kind in ("Neg",):
        return _witness(operands[0], signals, windows, step)
    if kind in ("Conjunction", "Disjunction", "Implies"):
        values = [_evaluate(child, signals, windows)[step] for child in operands]
        if kind == "Implies":
            values[0] = -values[0]
        pick = _decisive(np.asarray(values, float), kind == "Conjunction")
        return _witness(operands[pick], signals, windows, step)
    if kind not in _LEAST + _LARGEST:
        return step
    body = np.asarray(_evaluate(operands[0], signals, windows), float)
    n = windows.t.size
    if kind in ("Always", "Eventually"):
        lo, hi = step, n
    elif kind in ("Historically", "Once"):
        lo, hi = 0, step + 1
    else:
        los, his = windows.ranges(params[0], params[1], kind in ("TimedHistorically", "TimedOnce"))
        lo, hi = int(los[step]), int(his[step])
    if lo >= hi:
        return step
    at = lo + _decisive(body[lo:hi], kind in _LEAST)
    return _witness(operands[0], signals, windows, at)


def decided_at(requirement: Requirement, signals: Mapping[str, Array]) -> float:
    """The time at which the formula's robustness at ``t_0`` is decided (:func:`_witness`)."""
    t = np.asarray(signals["t"], float)
    return float(t[_witness(parse(requirement), signals, _Windows(t), 0)])


def first_violated(requirement: Requirement, signals: Mapping[str, Array]) -> float | None:
    """The earliest time at which the run up to it already violates the formula, or ``None``.

    Only for a formula a prefix decides (:func:`decided_on_prefix`), whose robustness at ``t_0``
    is negative (or not a number) on the whole run: then a prefix that violates it makes every
    longer one violate it too, so the shortest is found by bisection on the prefix's length.
    For ``always (abs(tau1) < 60)`` it is where ``|tau1|`` first reaches 60, while the
    robustness is decided (:func:`decided_at`) where ``|tau1|`` is largest.
    """
    tree = parse(requirement)
    t = np.asarray(signals["t"], float)

    def violates(end: int) -> bool:
        prefix = {name: np.asarray(values)[:end] for name, values in signals.items()}
        value = float(_evaluate(tree, prefix, _Windows(t[:end]))[0])
        return not value >= 0.0

    if not decided_on_prefix(tree) or not violates(len(t)):
        return None
    low, high = 1, len(t)  # violates(high) holds; find the least such length
    while low < high:
        middle = (low + high) // 2
        if violates(middle):
            high = middle
        else:
            low = middle + 1
    return float(t[high - 1])


def robustness(requirement: Requirement, signals: Mapping[str, Array]) -> Array:
    """The formula's robustness at every step of the trace whose signals these are."""
    tree = parse(requirement)
    t = np.asarray(signals["t"], float)
    return np.asarray(_evaluate(tree, signals, _Windows(t)), float)


def decided_on_prefix(node: Node, positive: bool = True) -> bool:
    """Whether a violation seen on a prefix of a run is a violation of the whole run.

    That holds for a safety formula: predicates under ``and``/``or``, future operators that can only
    fail more on a longer run (``always`` under an even number of negations, ``eventually`` under an
    odd one), and past operators, which a prefix decides.
    """
    kind, operands, _ = node
    if kind in ("predicate", "signal", "constant"):
        return True
    if kind == "Neg":
        return decided_on_prefix(operands[0], not positive)
    if kind in ("Conjunction", "Disjunction"):
        return all(decided_on_prefix(child, positive) for child in operands)
    if kind == "Implies":
        return decided_on_prefix(operands[0], not positive) and decided_on_prefix(
            operands[1], positive
        )
    if kind in ("Always", "TimedAlways"):
        return positive and decided_on_prefix(operands[0], positive)
    if kind in ("Eventually", "TimedEventually"):
        return not positive and decided_on_prefix(operands[0], positive)
    if kind in ("Historically", "Once", "TimedHistorically", "TimedOnce"):
        return decided_on_prefix(operands[0], positive)
    if kind in ("Iff", "Xor"):  # both polarities at once: decided where nothing is temporal
        return all(_atemporal(child) for child in operands)
    return False


def _atemporal(node: Node) -> bool:
    kind, operands, _ = node
    if kind in ("predicate", "signal", "constant"):
        return True
    temporal = ("Always", "Eventually", "Historically", "Once")
    return kind.removeprefix("Timed") not in temporal and all(_atemporal(c) for c in operands)


# -- requirements as properties --------------------------------------------------------------

#: The unit of a requirement's margin, its robustness: that of the formula's signals.
UNIT = "robustness"


def checked(requirements: Iterable[Requirement], horizon: float | None = None) -> tuple[str, ...]:
    """The names of requirements that can be checked beside the built-in properties.

    A check, a search and a re-check take the requirements as an argument (so that they reach
    another process, a Dask worker, with the work); this refuses, before any of it starts,
    what would make a name ambiguous or a formula unmonitorable.

    Raises
    ------
    RequirementError
        For a name a built-in property has, a name given twice, or a formula :func:`parse`
        refuses (its time bounds against ``horizon``).
    """
    names: list[str] = []
    for requirement in requirements:
        if requirement.name in catalog.PROPERTIES:
            raise _refuse(requirement, "the name of a built-in property; choose another")
        if requirement.name in names:
            raise _refuse(requirement, "named twice")
        parse(requirement, horizon)
        names.append(requirement.name)
    return tuple(names)


def claim_of(name: str, requirement: Requirement | None = None) -> str:
    """The claim a property states, as every table shows it.

    It is the catalog's for a built-in property, ``STL requirement <formula>`` for a requirement.
    """
    return catalog.CLAIMS[name] if requirement is None else as_property(requirement).claim


def as_property(requirement: Requirement) -> Property:
    """A requirement as the catalog's record of a trace property (its claim and unit)."""
    return Property(requirement.name, f"STL requirement {requirement.formula}", "trace", UNIT)


def monitor(requirement: Requirement, trace: Any) -> tuple[Array, float, bool]:
    """``(series, witness, decided)`` of a requirement on a trace.

    ``series`` is the formula's robustness at every step; ``witness`` the time at which its
    robustness at ``t_0`` is decided (:func:`_witness`: for ``always[10:30] p``, where ``p`` is
    least within the window); ``decided`` whether a violation on a prefix of the run is one of the
    whole run (:func:`decided_on_prefix`).
    """
    tree = parse(requirement)
    signals = signals_of(trace)
    windows = _Windows(signals["t"])
    series = np.asarray(_evaluate(tree, signals, windows), float)
    witness = _witness(tree, signals, windows, 0)
    return series, float(signals["t"][witness]), decided_on_prefix(tree)


__all__ = [
    "TRACE_SIGNALS",
    "UNIT",
    "Requirement",
    "RequirementError",
    "as_property",
    "checked",
    "claim_of",
    "decided_at",
    "decided_on_prefix",
    "first_violated",
    "load_file",
    "monitor",
    "parse",
    "parse_option",
    "robustness",
    "signals_of",
]
