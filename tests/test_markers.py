"""The markers `liggghts` and `mpi` are checked, and a missing launcher fails (tests/conftest.py).

References: the launch log the session's launcher wrapper writes (one line per start of the launcher, with
the test and the MPI world size), and the rule marker_problem applies to it; the test sources, scanned for
skips.
"""
from __future__ import annotations

import ast
import os
from pathlib import Path

import pytest

import conftest
from deckkit import header

TESTS = Path(__file__).resolve().parent


def test_the_rule_names_what_a_launching_test_lacks():
    assert conftest.marker_problem({"liggghts", "mpi"}, [1, 2]) is None
    assert conftest.marker_problem(set(), []) is None                       # no launch: no marker needed
    assert "lacks @pytest.mark.liggghts" in conftest.marker_problem(set(), [1])
    msg = conftest.marker_problem({"liggghts"}, [2, 2, 1])
    assert msg.endswith("lacks @pytest.mark.mpi") and "up to 2 MPI rank(s)" in msg
    assert "@pytest.mark.liggghts and @pytest.mark.mpi" in conftest.marker_problem({"parametrize"}, [2])


@pytest.mark.liggghts
@pytest.mark.mpi
def test_the_wrapper_notes_each_start_with_its_test_and_ranks(run_deck, request):
    # the launcher every test uses is the session's wrapper, and a run on 2 ranks is noted twice (one line a
    # rank) under this test's id: the evidence the marker check judges
    assert Path(os.environ["JAMROD_LAUNCHER"]).parent == conftest.LAUNCH_LOG.parent
    run_deck(header(sort=False) + "run 0\n", np=2)
    lines = [ln.split("\t") for ln in conftest.LAUNCH_LOG.read_text().splitlines()]
    mine = [int(r) for t, r in lines if t.rsplit(" (", 1)[0] == request.node.nodeid]
    assert mine == [2, 2]


def test_no_test_skips():
    # a missing launcher (or mpirun, or Debian's liggghts) is a failure: no test skips, conditionally or not
    found = []
    for path in sorted(TESTS.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Attribute) and node.attr in ("skip", "skipif", "importorskip") and \
                    isinstance(node.value, (ast.Name, ast.Attribute)) and \
                    ast.unparse(node.value) in ("pytest", "pytest.mark"):
                found.append(f"{path.name}:{node.lineno}: {ast.unparse(node)}")
    assert not found, "tests that skip:\n" + "\n".join(found)
