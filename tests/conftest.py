"""Shared fixtures: running small decks through the real launcher."""
from __future__ import annotations

from pathlib import Path

import pytest

from jamrod.run import engine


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


@pytest.fixture(scope="session")
def launcher() -> Path:
    return engine.find_launcher()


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
