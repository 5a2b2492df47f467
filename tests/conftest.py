"""Shared fixtures: running small decks through the real launcher; the markers of tests that run it.

Markers: a test that runs LIGGGHTS (through any path: run_deck, run_case, a sweep, the `jamrod` command
in a subprocess) carries `liggghts`; one that runs it on more than one MPI rank also carries `mpi`
(pyproject.toml). This is checked, not trusted: for the session, JAMROD_LAUNCHER points at a wrapper that
notes each start of the launcher (the test running, from PYTEST_CURRENT_TEST, which subprocesses inherit,
and the MPI world size) and then becomes the launcher (exec). A test that started it, or uses a fixture
whose set-up did, without the marker(s) fails, naming them (marker_problem). A launcher that is not built fails the tests that need
it (the `launcher` fixture), never skips them.
"""
from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path

import pytest

from jamrod.run import engine

REAL_LAUNCHER = Path(os.environ.get("JAMROD_LAUNCHER") or engine.LAUNCHER)
LAUNCH_LOG = Path(tempfile.mkdtemp(prefix="jamrod-launches-")) / "launches.tsv"


def _install_wrapper() -> None:
    """JAMROD_LAUNCHER -> a shell wrapper that appends "<test node id> (<phase>)\t<ranks>" to LAUNCH_LOG."""
    if not REAL_LAUNCHER.is_file():
        return  # find_launcher() names the missing file; the tests that need it fail
    wrapper = LAUNCH_LOG.parent / "liggghts-jamrod"
    wrapper.write_text("#!/bin/sh\n"
                       'printf "%s\\t%s\\n" "$PYTEST_CURRENT_TEST" "${OMPI_COMM_WORLD_SIZE:-${PMI_SIZE:-1}}" '
                       f'>> "{LAUNCH_LOG}"\n'
                       f'exec "{REAL_LAUNCHER}" "$@"\n')
    wrapper.chmod(wrapper.stat().st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
    os.environ["JAMROD_LAUNCHER"] = str(wrapper)


_install_wrapper()
_log_offset = {"n": 0}


def launches_since_last_read() -> list[tuple[str, int]]:
    """(test node id, MPI ranks) of every launcher start noted since the last call."""
    if not LAUNCH_LOG.is_file():
        return []
    with open(LAUNCH_LOG) as fh:
        fh.seek(_log_offset["n"])
        text = fh.read()
        _log_offset["n"] = fh.tell()
    out = []
    for line in text.splitlines():
        test, _, ranks = line.rpartition("\t")
        out.append((test.rsplit(" (", 1)[0], int(ranks) if ranks.isdigit() else 1))
    return out


def marker_problem(markers: set[str], ranks: list[int]) -> str | None:
    """What a test whose launches (its own and its fixtures') ran on `ranks` MPI ranks lacks, or None."""
    if not ranks:
        return None
    missing = [m for m, needed in (("liggghts", True), ("mpi", max(ranks) > 1)) if needed and m not in markers]
    if not missing:
        return None
    return (f"this test runs LIGGGHTS (up to {max(ranks)} MPI rank(s), itself or through its fixtures) but lacks "
            + " and ".join(f"@pytest.mark.{m}" for m in missing))


_pending: list[tuple[str, int]] = []        # launches read, not yet judged
_launching_fixtures: dict[str, int] = {}    # fixture name -> the most MPI ranks its set-up started
_RANKS = pytest.StashKey[list]()            # per test: the ranks of the launches of its phases so far


def _read_launches() -> None:
    _pending.extend(launches_since_last_read())


@pytest.hookimpl(hookwrapper=True)
def pytest_fixture_setup(fixturedef, request):
    """A fixture whose set-up starts the launcher (a module's shared run) makes every test using it a
    LIGGGHTS test, also those that find it already set up."""
    _read_launches()
    before = len(_pending)
    yield
    _read_launches()
    started = [r for _, r in _pending[before:]]
    if started:
        _launching_fixtures[fixturedef.argname] = max(max(started), _launching_fixtures.get(fixturedef.argname, 0))


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """Launches are gathered over a test's set-up, call and teardown and judged once, at the teardown."""
    outcome = yield
    report = outcome.get_result()
    _read_launches()
    ranks = item.stash.setdefault(_RANKS, [])
    ranks += [r for test, r in _pending if test == item.nodeid]
    _pending.clear()
    if call.when != "teardown":
        return
    ranks += [_launching_fixtures[f] for f in getattr(item, "fixturenames", ()) if f in _launching_fixtures]
    problem = marker_problem({m.name for m in item.iter_markers()}, ranks)
    if problem and not report.failed:
        report.outcome = "failed"
        report.longrepr = f"{item.nodeid}: {problem}"



@pytest.fixture(scope="session")
def launcher() -> Path:
    """The launcher (the session's wrapper of build/liggghts-jamrod); a failure when it is not built."""
    if not REAL_LAUNCHER.is_file():
        pytest.fail(f"launcher {REAL_LAUNCHER} not found: run `make build` first (a missing launcher fails)")
    return engine.find_launcher()


class DeckRun:
    """Result of a deck run: folder, return code, error line, log text."""

    def __init__(self, cwd: Path, proc, log: str = "log.liggghts"):
        self.cwd = Path(cwd)
        self.proc = proc
        self.returncode = proc.returncode
        self.log_path = self.cwd / log
        self.log = self.log_path.read_text(errors="replace") if self.log_path.is_file() else ""
        self.error = engine.error_message(cwd, proc, log) if proc.returncode else ""

    def path(self, name: str) -> Path:
        return self.cwd / name


@pytest.fixture
def run_deck(tmp_path, launcher):
    """run_deck(text, np=1, variables=None, expect_ok=True, name='in.deck', files=None) -> DeckRun.

    Writes `text` (and `files`, {name: text}, beside it) into a fresh folder and runs it; with
    expect_ok the test fails with the LIGGGHTS error line when the run does not succeed.
    """
    counter = {"n": 0}

    def _run(text: str, np: int = 1, variables: dict | None = None, expect_ok: bool = True,
             name: str = "in.deck", timeout: float = 600, files: dict | None = None) -> DeckRun:
        counter["n"] += 1
        cwd = tmp_path / f"run{counter['n']}"
        cwd.mkdir()
        (cwd / name).write_text(text)
        for file_name, content in (files or {}).items():
            (cwd / file_name).write_text(content)
        proc = engine.run_liggghts(name, cwd, np=np, variables=variables, timeout=timeout)
        run = DeckRun(cwd, proc)
        if expect_ok and run.returncode != 0:
            pytest.fail(f"LIGGGHTS run failed ({run.returncode}): {run.error}\n{run.log[-2000:]}")
        return run

    return _run
