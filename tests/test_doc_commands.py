"""Every `jamrod` and `make` command that README.md and docs/*.md show runs, in its cheap form.

The extraction and the cheap forms (20 steps for a run, `make -n`, --help for a bare subcommand,
synopses left out, a small allow-list) are tests/doc_commands.py's. The commands left out (synopses and the
allow-list's) are not parametrised: one test counts them and checks each is one. A command on more than one
MPI rank (`--np N`, N > 1) carries the `mpi` marker. Commands run in page order
(README.md, then docs/ by name), each page in a scratch folder of its own whose runs/ stands for the
project's, so a page's `jamrod analyze runs/X` reads the run its `jamrod run X` made. Reference: the command's own
exit code (0; `--collect` may say 1) and, for a failure, its output in the message.
KNOWN_BROKEN lists today's examples that fail for a reason another change fixes (strict xfail:
the test says so when they start to pass, or vanish from the pages).
"""
from __future__ import annotations

import contextlib
import io
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

import doc_commands as dc

pytestmark = pytest.mark.liggghts

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]

# command -> why it fails today (the change that fixes it is elsewhere)
KNOWN_BROKEN = {
    "jamrod run 3d_jammed --set n_core=41": "the case refuses 41 nodes for its 6-bead rings (case structure)",
}


def all_commands() -> list[dc.Command]:
    seen, out = set(), []
    for page in PAGES:
        for cmd in dc.commands(page, ROOT):
            if cmd.text not in seen:  # a command shown twice runs once, where it first appears
                seen.add(cmd.text)
                out.append(cmd)
    return out


def ranks(cmd: dc.Command) -> int:
    """The MPI ranks a command asks for (`--np N`; 1 without)."""
    argv = shlex.split(cmd.text)
    at = [k for k, tok in enumerate(argv[:-1]) if tok == "--np"]
    return max([int(argv[k + 1]) for k in at if argv[k + 1].isdigit()] or [1])


PLANNED = [(c, dc.plan(c.text)) for c in all_commands()]
COMMANDS = [c for c, (kind, _) in PLANNED if kind != "skip"]
LEFT_OUT = [(c, reason) for c, (kind, reason) in PLANNED if kind == "skip"]


def test_the_extractor_finds_commands_in_blocks_and_spans_and_nothing_in_prose(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("jamrod reproduces every scene (prose)\n\n    jamrod run a   # an indented block\n\n"
                    "```sh\n$ make setup && jamrod run b \\\n  --np 2\necho x | jamrod plot runs/b\n```\n"
                    "Run `jamrod run c --set x=1` or ``make test``; `jamrod run CASE` is a synopsis.\n"
                    "- a list item\n    jamrod is continued prose here\n")
    found = [c.text for c in dc.commands(page, tmp_path)]
    assert found == ["jamrod run a", "make setup", "jamrod run b --np 2", "jamrod plot runs/b",
                     "jamrod run c --set x=1", "make test", "jamrod run CASE"]
    assert dc.plan("jamrod run CASE")[0] == "skip"
    assert dc.plan("make test") == ("run", (["make", "-n", "test"], {0}, ""))
    assert dc.plan("jamrod run c --var steps=99") == ("run", (["jamrod", "run", "c", "--var", "steps=20"], {0}, ""))
    assert dc.plan("jamrod render") == ("run", (["jamrod", "render", "--help"], {0}, ""))
    assert dc.plan("jamrod run --resume") == ("run", (["jamrod", "run", "--help"], {0}, ""))


def test_the_pages_show_commands():
    assert len(COMMANDS) > 20 and any(c.page == "README.md" for c in COMMANDS)


def test_the_commands_left_out_are_synopses_or_allow_listed():
    # Not run: a synopsis (a placeholder among its words, the extractor's rule) or a command the allow-list
    # skips with its reason. Counted: a placeholder rule that matched real examples would leave out most of
    # them (today 48 commands run and 28 synopses are left out).
    wrong = [c.id for c, _ in LEFT_OUT
             if not any(dc.PLACEHOLDER.search(tok) for tok in shlex.split(c.text)[1:])
             and dc.ALLOW_LIST.get(c.text, ("",))[0] != "skip"]
    assert not wrong, f"left out but neither a synopsis nor allow-listed: {wrong}"
    synopses = sum(1 for c, _ in LEFT_OUT if c.text not in dc.ALLOW_LIST)
    assert 0 < synopses < len(COMMANDS), f"{synopses} synopses left out, {len(COMMANDS)} commands run"


WORKSPACES: dict[str, Path] = {}


@pytest.fixture
def workspace(cmd, tmp_path_factory, monkeypatch):
    """The page's scratch folder (one per page, kept across its commands) standing in for the checkout's
    runs/ (jamrod.paths.RUNS_DIR and its importers), and the working folder of the command."""
    from jamrod import paths
    from jamrod.run import runner

    folder = WORKSPACES.get(cmd.page)
    if folder is None:
        folder = WORKSPACES[cmd.page] = tmp_path_factory.mktemp("doc_commands")
    monkeypatch.setattr(paths, "RUNS_DIR", folder / "runs")
    monkeypatch.setattr(runner, "RUNS_DIR", folder / "runs")
    monkeypatch.chdir(folder)
    return folder


def run_jamrod(argv: list[str]) -> tuple[int, str]:
    from jamrod.cli import main

    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
        try:
            code = main(argv)
        except SystemExit as exc:  # --help
            code = exc.code if isinstance(exc.code, int) else 0
    return code, out.getvalue()


def ensure_runs(argv: list[str], workspace: Path) -> None:
    """What the command reads and no earlier command made: a runs/<case> folder it names (a 20-step run
    of <case>), or the folder a --resume continues (the same command without --resume, first)."""
    for folder in dc.run_folders(argv):
        if not (workspace / folder).is_dir():
            case = Path(folder).name.split("__")[0]
            code, out = run_jamrod(["run", case, "--var", f"steps={dc.STEPS_RUN}"])
            assert code == 0, f"making {folder} for the command: {out[-2000:]}"
    target = resume_target(argv)
    if target is not None and not target.is_dir():
        code, out = run_jamrod([tok for tok in argv[1:] if tok != "--resume"])
        assert code == 0, f"making {target} for the command: {out[-2000:]}"


def resume_target(argv: list[str]) -> Path | None:
    """The folder `jamrod run CASE --resume` or `jamrod sweep NAME --resume` continues when it names none."""
    from jamrod.case import cases
    from jamrod.run import runner, sweeps

    if "--resume" not in argv or "-o" in argv:
        return None
    at = argv.index("--resume")
    if argv[1] == "run" and (at + 1 == len(argv) or argv[at + 1].startswith("-")):
        sets = [argv[k + 1] for k, tok in enumerate(argv) if tok == "--set"]
        return runner.default_run_dir(cases.load_case(argv[2], dict(cases.parse_override(t) for t in sets)))
    if argv[1] == "sweep":
        return runner.RUNS_DIR / sweeps.load_sweep(argv[2])["name"]
    return None


@pytest.mark.parametrize("cmd", [pytest.param(c, marks=[pytest.mark.mpi] if ranks(c) > 1 else [])
                                 for c in COMMANDS], ids=[c.id for c in COMMANDS])
def test_the_command_runs(cmd, workspace, request):
    if cmd.text in KNOWN_BROKEN:
        request.applymarker(pytest.mark.xfail(reason=KNOWN_BROKEN[cmd.text], strict=True))
    kind, value = dc.plan(cmd.text)
    assert kind == "run", cmd.id  # the left-out commands are not parametrised
    argv, allowed, needed = value
    if argv[0] == "make":
        proc = subprocess.run(argv, cwd=ROOT, capture_output=True, text=True, timeout=120)
        code, out = proc.returncode, proc.stdout + proc.stderr
    else:
        ensure_runs(argv, workspace)
        code, out = run_jamrod(argv[1:])
    assert code in allowed, f"{cmd.id}\n  ran as: {' '.join(argv)}\n  exit {code}:\n{out[-3000:]}"
    assert needed in out and "Traceback" not in out, out[-3000:]
