"""The packages' import graph has no circle, and no library module imports the command line.

Every ``import`` and ``from ... import`` statement in ``controller/`` and ``verification/``
counts, wherever it stands: at the top, inside a function (a deferred import is still a
dependency) or under ``TYPE_CHECKING`` (a type that cannot be named without the other
module is one too).
"""

from __future__ import annotations

import ast
import functools
from pathlib import Path

import pytest
from helpers import ROOT

PACKAGES = ("controller", "verification")
#: Modules that exist to be run, not imported: they may import anything.
ENTRY_POINTS = frozenset({"verification.__main__", "verification.cli"})


def modules() -> dict[str, Path]:
    found = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            found[".".join(parts)] = path
    return found


def imported(name: str, path: Path, known: set[str]) -> set[str]:
    """The project modules that module ``name`` (at ``path``) imports, resolved to modules."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    targets: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            candidates = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                stem = ".".join(base + ([node.module] if node.module else []))
            else:
                stem = node.module or ""
            # `from verification import cli` imports the module `verification.cli`;
            # `from controller import Scenario`, the package that re-exports the name.
            candidates = [
                f"{stem}.{alias.name}" if f"{stem}.{alias.name}" in known else stem
                for alias in node.names
            ]
        else:
            continue
        for candidate in candidates:
            while candidate and candidate not in known:
                candidate = candidate.rpartition(".")[0]
            # Importing a module runs its packages' __init__ first anyway: a module that
            # names its own package adds no edge of its own.
            if candidate and candidate != name and not name.startswith(candidate + "."):
                targets.add(candidate)
    return targets


@functools.cache
def graph() -> dict[str, set[str]]:
    found = modules()
    known = set(found)
    return {name: imported(name, path, known) for name, path in found.items()}


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(edges[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return found


def test_the_walker_sees_a_circle_and_a_deferred_import(tmp_path: Path) -> None:
    (tmp_path / "a.py").write_text("from pkg import b\n")
    (tmp_path / "b.py").write_text("def f():\n    from pkg.a import thing\n")
    (tmp_path / "c.py").write_text("from . import a\nfrom pkg import name\n")
    known = {"pkg", "pkg.a", "pkg.b", "pkg.c"}
    edges = {f"pkg.{m}": imported(f"pkg.{m}", tmp_path / f"{m}.py", known) for m in "abc"}
    assert edges == {"pkg.a": {"pkg.b"}, "pkg.b": {"pkg.a"}, "pkg.c": {"pkg.a"}}
    assert cycles(edges) == [["pkg.a", "pkg.b"]]


def test_the_packages_have_no_import_circle() -> None:
    edges = graph()
    assert len(edges) > 20, "the walker found too few modules to mean anything"
    assert cycles(edges) == []


@pytest.mark.parametrize("name", sorted(set(modules()) - ENTRY_POINTS))
def test_no_library_module_imports_the_command_line(name: str) -> None:
    assert "verification.cli" not in graph()[name]


#: Public names two modules define on purpose: the array alias, and the fast path's mirrors of
#: controller/'s API (``evaluate``: the field's signals; ``integrate``: one integrator each),
#: always called through their module.
SHARED_NAMES = frozenset({"Array", "evaluate", "integrate"})


def definitions() -> dict[str, list[str]]:
    """Public module-level names (functions, classes, assigned constants) -> defining modules."""
    found: dict[str, list[str]] = {}
    for name, path in modules().items():
        for node in ast.parse(path.read_text(), str(path)).body:
            if isinstance(node, ast.FunctionDef | ast.ClassDef):
                names = [node.name]
            elif isinstance(node, ast.Assign):
                names = [t.id for t in node.targets if isinstance(t, ast.Name)]
            elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
                names = [node.target.id]
            else:
                names = []
            for defined in names:
                if not defined.startswith("_"):
                    found.setdefault(defined, []).append(name)
    return found


def test_no_two_modules_give_one_name_two_meanings() -> None:
    twice = {n: m for n, m in definitions().items() if len(m) > 1 and n not in SHARED_NAMES}
    assert twice == {}


#: The layers of the packages, lowest first, as the data flows: scenario -> fast path ->
#: simulate -> trace -> properties -> proofs -> re-checks -> recording -> search -> claims ->
#: outputs -> campaign -> command line. A layer is a set of subpackages and modules; a module
#: imports only modules of its own layer or of layers below it.
LAYERS: tuple[tuple[str, frozenset[str]], ...] = (
    ("the paper", frozenset({"controller"})),
    (
        "vocabulary",
        frozenset({"verification._lazy", "verification.catalog", "verification.files",
                   "verification.panel"}),
    ),
    ("scenarios", frozenset({"verification.scenarios"})),
    ("fast path", frozenset({"verification.fastpath"})),
    ("simulation", frozenset({"verification.simulation"})),
    ("properties", frozenset({"verification.properties"})),
    ("proofs", frozenset({"verification.proofs"})),
    ("re-checks", frozenset({"verification.rechecks"})),
    ("recordings", frozenset({"verification.recordings"})),
    ("search", frozenset({"verification.search", "verification.iid"})),
    ("claims", frozenset({"verification.claims"})),
    ("outputs", frozenset({"verification.outputs"})),
    ("campaign", frozenset({"verification.campaign"})),
    ("public API", frozenset({"verification"})),
    ("command line", ENTRY_POINTS),
)  # fmt: skip
#: The layers that render outputs (figures, recordings, the console), and the campaign, which
#: loads Rerun in its workers before their first recording.
OUTPUTS = frozenset({"verification.recordings", "verification.outputs", "verification.campaign"})


def member(name: str, members: frozenset[str]) -> bool:
    """Whether module ``name`` is one of ``members`` or inside one of their packages (the root
    package ``verification`` holds only itself: its modules each have a layer of their own)."""
    return name in members or any(name.startswith(m + ".") for m in members if m != "verification")


def layer_of(name: str) -> int:
    """The index in :data:`LAYERS` of the layer that module ``name`` belongs to."""
    for index, (_, members) in enumerate(LAYERS):
        if member(name, members):
            return index
    raise AssertionError(f"{name} belongs to no layer of LAYERS: name its layer")


def upward(edges: dict[str, set[str]]) -> list[tuple[str, str]]:
    """The imports that go up a layer."""
    return sorted(
        (source, target)
        for source, targets in edges.items()
        for target in targets
        if layer_of(target) > layer_of(source)
    )


def third_party(path: Path) -> set[str]:
    """The top-level third-party packages a module imports, wherever the statement stands."""
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
            found.add(node.module.split(".")[0])
    return found


def test_every_module_has_a_layer_and_no_import_goes_up() -> None:
    edges = graph()
    for name in edges:
        layer_of(name)
    assert upward(edges) == []


def test_the_layer_contract_sees_an_edge_that_goes_up() -> None:
    """The scenario space importing the properties (and through them the compiled kernel)
    is the edge the contract exists to refuse."""
    edges = {name: set(targets) for name, targets in graph().items()}
    edges["verification.scenarios._space"].add("verification.properties._trace")
    assert upward(edges) == [("verification.scenarios._space", "verification.properties._trace")]


def test_numba_stays_in_the_fast_path_and_the_renderers_in_the_outputs() -> None:
    fast_path = dict(LAYERS)["fast path"]
    for name, path in modules().items():
        imported_here = third_party(path)
        if "numba" in imported_here:
            assert member(name, fast_path), name
        if imported_here & {"matplotlib", "rerun"}:
            assert member(name, OUTPUTS), name


def private_owner(target: str) -> str | None:
    """The package a dotted name is private to: the one holding its first ``_`` part
    (``verification.fastpath._kernel.pack`` -> ``verification.fastpath``), ``None`` if public."""
    parts = target.split(".")
    for i, part in enumerate(parts):
        if part.startswith("_") and not (part.startswith("__") and part.endswith("__")):
            return ".".join(parts[:i])
    return None


def private_uses(name: str, path: Path) -> list[str]:
    """The private names module ``name`` imports from outside the package they belong to:
    private modules and private attributes alike, in ``import`` and ``from`` statements."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                stem = ".".join(base + ([node.module] if node.module else []))
            else:
                stem = node.module or ""
            targets = [f"{stem}.{alias.name}" for alias in node.names]
        elif isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        else:
            continue
        for target in targets:
            if not target.startswith(tuple(p + "." for p in PACKAGES)):
                continue
            owner = private_owner(target)
            if owner is not None and not (name == owner or name.startswith(owner + ".")):
                found.append(f"{name}:{node.lineno} imports {target}")
    return found


def test_the_private_name_rule_sees_a_private_import_across_packages(tmp_path: Path) -> None:
    source = tmp_path / "m.py"
    source.write_text(
        "from verification.fastpath import _kernel\n"
        "from verification.fastpath._facade import fast_path\n"
        "from verification.properties import _pairs\n"
        "from verification.fastpath import fast_path\n"
    )
    inside = private_uses("verification.fastpath._other", source)
    assert inside == ["verification.fastpath._other:3 imports verification.properties._pairs"]
    assert len(private_uses("verification.search._check", source)) == 3


def test_no_library_module_imports_a_private_name_of_another_package() -> None:
    found = [use for name, path in modules().items() for use in private_uses(name, path)]
    assert found == []


#: The private names a test or benchmark file may still import, each for a reason of its own:
#: white-box tests of compiled internals and bit-for-bit tests of an internal optimisation,
#: and monkeypatches of a name a private module looks up directly, with no public seam.
PRIVATE_ALLOWED: dict[str, frozenset[str]] = {
    # The compiled 5(4) pair itself: its tableau (_A, _P), dense output (_dense), status codes
    # (_OUTSIDE), MUTATION_SLOT and _at_run_time, against scipy's RK45 and controller/.
    "tests/verification/test_kernel.py": frozenset({"verification.fastpath._kernel"}),
    # The compiled DOP853: hermite5, _inside_between, keeps_region's statuses on planted
    # fields (MUTATION_SLOT) and its tableau against scipy's coefficients.
    "tests/verification/test_dop853.py": frozenset(
        {"verification.fastpath._dop853", "verification.fastpath._kernel",
         "verification.fastpath._dop853_tableau"}
    ),
    # numba's cache loader patched by the fast path (_load_overload, install).
    "tests/verification/test_numba_cache.py": frozenset({"verification.fastpath._numba_cache"}),
    # The maps' picklable member (_Kept) and the maps' DOP853 compiled for one signature.
    "tests/verification/test_feasible.py": frozenset(
        {"verification.search._feasible._Kept", "verification.fastpath._dop853"}
    ),
    # Bit-for-bit tests of internal optimisations: the stencil evaluated in one call
    # (_flow_rates), the margins' memo (_margins), the moved states in one call (_moved).
    "tests/verification/test_properties.py": frozenset(
        {"verification.properties._proof", "verification.properties._closed_loop"}
    ),
    # The kill table's interrupts (checks in subprocesses, signalled) stubbed, to see its rows
    # of the planted false claims alone.
    "tests/verification/proofs/test_planted.py": frozenset({"verification.search._kill"}),
    # The recordings' writer process, killed to see the recording written here instead.
    "tests/verification/test_recording.py": frozenset({"verification.recordings._aside"}),
    # The evidence's own paper_run and random_workspace, planted: its callers use the names
    # directly, and no argument plants a defect in the i.i.d. draws or one integrator alone.
    "tests/verification/test_claims.py": frozenset({"verification.claims._evidence"}),
    # The runs the audit and the recording make (simulate, looked up in those modules):
    # interrupted on the third run, and their horizons recorded.
    "tests/verification/test_cli.py": frozenset({"verification.rechecks._audit"}),
    "tests/verification/test_search.py": frozenset(
        {"verification.rechecks._audit", "verification.search._persist"}
    ),
    # The lazy facades' reader, checked against what mypy sees.
    "tests/test_public_api.py": frozenset({"verification._lazy.exports"}),
    # Timings of the maps' own run (_kept_run, _reference_start) and DOP853's step count.
    "benchmarks/bench.py": frozenset(
        {"verification.fastpath._dop853", "verification.fastpath._kernel",
         "verification.search._feasible._kept_run",
         "verification.search._feasible._reference_start"}
    ),
    # The campaign's cost broken down by stage, timing internal steps and patching record.
    "benchmarks/campaign_bench.py": frozenset(
        {"verification.properties._trace", "verification.search._check",
         "verification.search._persist"}
    ),
}  # fmt: skip


def checked_files() -> dict[str, Path]:
    """Every test and benchmark file, by its path from the root."""
    paths = [*sorted((ROOT / "tests").rglob("*.py")), *sorted((ROOT / "benchmarks").rglob("*.py"))]
    found = {path.relative_to(ROOT).as_posix(): path for path in paths}
    return found


def test_no_test_imports_a_private_name_but_those_allowed() -> None:
    """A test file belongs to no package: any private name of controller/ or verification/
    it imports counts, but those :data:`PRIVATE_ALLOWED` names with their reason."""
    found, used = [], set()
    for name, path in checked_files().items():
        for use in private_uses(name.removesuffix(".py").replace("/", "."), path):
            target = use.rpartition(" imports ")[2]
            if target in PRIVATE_ALLOWED.get(name, frozenset()):
                used.add((name, target))
            else:
                found.append(f"{name}: {use}")
    assert found == []
    allowed = {(name, target) for name, targets in PRIVATE_ALLOWED.items() for target in targets}
    assert allowed - used == set(), "an allowed private name no test imports any more"
