"""Adaptation laws from installed packages: the entry-point group ``blf_harness.laws``.

The harness's own mutants come in that way, so every process (a Dask worker included) knows
them without importing ``verification.fastpath._mutants``, and importing it changes no registry.
"""

from __future__ import annotations

from helpers import run_python

from controller import LAWS, laws
from controller.blf import LAW_PLUGINS


def test_importing_the_mutants_leaves_the_controllers_laws_as_they_are() -> None:
    from verification import fastpath as mutants

    assert list(LAWS) == ["paper", "sign-corrected"]
    planted = [d.planted_law for d in mutants.HARNESS_DEFECTS]
    names = [law.name for law in mutants.mutant_laws()]
    assert names == [m.law for m in mutants.MUTANTS] + planted
    known = laws()
    assert list(known)[:2] == ["paper", "sign-corrected"]
    assert set(names) <= set(known)
    assert all(known[m.law].mutation == m.code for m in mutants.MUTANTS)
    # A harness defect's law is its base law to controller/ (no mutation, the same sign); the
    # fast path alone plants its code.
    for defect in mutants.HARNESS_DEFECTS:
        law = known[defect.planted_law]
        assert law.mutation == 0 and law.sign == LAWS[defect.law].sign, defect
        assert mutants.DEFECT_CODES[defect.planted_law] == defect.code


def test_a_fresh_process_knows_a_mutant_law_it_never_imported() -> None:
    code = (
        "import sys\n"
        "from controller import LAWS, paper_static\n"
        "s = paper_static(law='mutant-kv-sign')\n"
        "print(s.law, sorted(LAWS))\n"
    )
    done = run_python(code)
    assert done.stdout.strip() == "mutant-kv-sign ['paper', 'sign-corrected']"


def test_the_project_declares_its_mutants_in_the_group() -> None:
    from importlib.metadata import entry_points

    named = {e.name: e.value for e in entry_points(group=LAW_PLUGINS)}
    assert named.get("mutants") == "verification.fastpath:mutant_laws"


def test_a_fresh_process_runs_a_harness_defect_by_its_law_alone() -> None:
    """A defect of the fast path travels as the scenario's law, as a Dask worker receives it:
    a process that never imported the mutants runs the defect (the half horizon reported as
    the whole is refused), and the base law it is planted under runs as written."""
    code = (
        "from controller import paper_static\n"
        "from verification import simulate\n"
        "from verification.simulation import IncompleteRun\n"
        "print(simulate(paper_static(law='sign-corrected', horizon=1.0)).status.completed)\n"
        "try:\n"
        "    simulate(paper_static(law='defect-half-horizon', horizon=1.0))\n"
        "except IncompleteRun as refused:\n"
        "    print('refused', 'does not cover its interval' in str(refused))\n"
    )
    done = run_python(code)
    assert done.stdout.split() == ["True", "refused", "True"], done.stdout
