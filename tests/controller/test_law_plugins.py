"""Adaptation laws from installed packages: the entry-point group ``blf_harness.laws``.

The harness's own mutants come in that way, so every process (a Dask worker included) knows
them without importing ``verification.fastpath._mutants``, and importing it changes no registry.
"""

from __future__ import annotations

import subprocess
import sys

from controller import LAWS, laws
from controller.blf import LAW_PLUGINS


def test_importing_the_mutants_leaves_the_controllers_laws_as_they_are() -> None:
    import verification.fastpath._mutants as mutants

    assert list(LAWS) == ["paper", "sign-corrected"]
    assert [law.name for law in mutants.mutant_laws()] == [m.law for m in mutants.MUTANTS]
    known = laws()
    assert list(known)[:2] == ["paper", "sign-corrected"]
    assert {m.law for m in mutants.MUTANTS} <= set(known)
    assert all(known[m.law].mutation == m.code for m in mutants.MUTANTS)


def test_a_fresh_process_knows_a_mutant_law_it_never_imported() -> None:
    code = (
        "import sys\n"
        "from controller import LAWS, paper_static\n"
        "s = paper_static(law='mutant-kv-sign')\n"
        "print(s.law, sorted(LAWS))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "mutant-kv-sign ['paper', 'sign-corrected']"


def test_the_project_declares_its_mutants_in_the_group() -> None:
    from importlib.metadata import entry_points

    named = {e.name: e.value for e in entry_points(group=LAW_PLUGINS)}
    assert named.get("mutants") == "verification.fastpath:mutant_laws"
