"""The `jamrod` and `make` commands a Markdown page shows, and the cheap form each is run in.

Extraction (``commands(path)``), generic to any page: fenced code blocks (``` or ~~~), indented
code blocks (4 spaces or a tab after a blank line) and inline code spans (`...`, ``...``) anywhere
else. In each, a leading ``$ `` prompt is dropped, lines ending in ``\\`` are joined, a ``#``
comment is cut, and the text is split at ``&&``, ``||``, ``;`` and ``|``; every piece whose first
word is ``jamrod`` or ``make`` is a command.

The cheap form (``plan(command)``) of a command, so a test can run all of them in minutes:

- a synopsis (a placeholder such as CASE, RUN_DIR, N, ``path/to/...``, ``<case>``, ``[...]``, ``...``, ``a|b``) is
  not an example: skipped, and counted;
- a subcommand alone or with an option only (`jamrod run`, `jamrod run --resume`, as prose names
  them) runs as ``--help``;
- ``make ...`` runs as ``make -n ...``: the target exists and its recipe expands (nothing is built,
  nothing recursive: `make test` inside the tests);
- ``jamrod run`` runs for 20 steps (``--var steps=20`` replaces any steps value); ``jamrod sweep``
  that runs points (not --emit, --collect) does so with ``--var steps=10``;
- every other command runs as written; ``--collect`` may exit 1 (it does until every run is ok);
- ALLOW_LIST maps the few commands that need another form to it (or to a reason to skip them).

Each page's commands run, in order, from a scratch folder of that page whose runs/ stands for the
project's (the test points jamrod.paths.RUNS_DIR there), so `jamrod analyze runs/3d_jammed` reads the
run the page's earlier `jamrod run 3d_jammed` made; a runs/<case> folder no earlier command made is
made by a 20-step run.
"""
from __future__ import annotations

import re
import shlex
from dataclasses import dataclass
from pathlib import Path

FENCE = re.compile(r"^\s*(```|~~~)")
INLINE = re.compile(r"(`+)(.+?)\1")
OPERATORS = {"&&", "||", ";", "|"}
PLACEHOLDER = re.compile(r"^[A-Z][A-Z0-9_]*$|^path/to/|<[^>]*>|\[|\]|\.\.\.|^[^=]*\|")
STEPS_RUN, STEPS_SWEEP = 20, 10
COMPLETE = {"list"}  # subcommands that take no argument: `jamrod list` is an example, not a name

# Commands whose cheap form is not the generic one: command -> ("run", replacement), ("skip", reason)
# or ("fails", text): a page shows how it fails; it must exit 1 with that text in its output.
ALLOW_LIST = {
    "make auto": ("skip", "LIGGGHTS' own build, run in LIGGGHTS' src/ folder, not a target of this Makefile"),
    "jamrod render --all": ("run", "jamrod render --help"),  # it rewrites decks/ of the checkout: test_decks checks it
    "jamrod run 3d_jammed --set core_youngs_modulus=1e9 --force": ("fails", "jamrod-status: unstable"),
}


@dataclass
class Command:
    page: str    # the page, relative to the repository
    line: int    # 1-based line of the code block or span
    text: str    # the command as the page writes it

    @property
    def id(self) -> str:
        return f"{self.page}:{self.line}: {self.text}"


def code_pieces(text: str) -> list[tuple[int, str]]:
    """(line, text) of every code block line and inline code span of a Markdown page."""
    out, fence, prev_blank, in_indented = [], None, True, False
    for i, line in enumerate(text.splitlines(), start=1):
        m = FENCE.match(line)
        if fence is not None:
            if m and m.group(1) == fence:
                fence = None
            else:
                out.append((i, line))
            continue
        if m:
            fence = m.group(1)
            continue
        indented = line.startswith(("    ", "\t")) and line.strip() != ""
        if indented and (prev_blank or in_indented):
            out.append((i, line.strip()))
            in_indented = True
        else:
            in_indented = indented and in_indented
            out += [(i, span.strip()) for _, span in INLINE.findall(line)]
        prev_blank = line.strip() == ""
    return out


def _joined(pieces: list[tuple[int, str]]) -> list[tuple[int, str]]:
    """Lines ending in a backslash joined with the next."""
    out, held = [], None
    for line, text in pieces:
        if held is not None:
            line, text = held[0], held[1] + " " + text
        if text.rstrip().endswith("\\"):
            held = (line, text.rstrip()[:-1])
            continue
        held = None
        out.append((line, text))
    return out


def split_commands(text: str) -> list[str]:
    """The jamrod/make commands of one shell line (prompt and comment dropped, split at operators)."""
    text = re.sub(r"^\s*\$\s+", "", text)
    try:
        lexer = shlex.shlex(text, posix=True, punctuation_chars=";&|")
        lexer.whitespace_split = True
        lexer.commenters = "#"
        tokens = list(lexer)
    except ValueError:  # an unclosed quote: prose, not a command
        return []
    out, current = [], []
    for tok in tokens + [";"]:
        if tok in OPERATORS:
            if current and current[0] in ("jamrod", "make"):
                out.append(shlex.join(current))
            current = []
        else:
            current.append(tok)
    return out


def commands(path: Path, root: Path) -> list[Command]:
    page = path.relative_to(root).as_posix()
    out = []
    for line, text in _joined(code_pieces(path.read_text())):
        out += [Command(page, line, cmd) for cmd in split_commands(text)]
    return out


def plan(cmd: str) -> tuple[str, object]:
    """("skip", reason), or ("run", (argv, allowed exit codes, text the output must hold)) for a command."""
    kind, value = ALLOW_LIST.get(cmd, ("generic", None))
    if kind == "skip":
        return "skip", value
    if kind == "fails":
        what, (argv, _, _) = plan_generic(cmd)
        return what, (argv, {1}, value)
    return plan_generic(value if kind == "run" else cmd)


def plan_generic(cmd: str) -> tuple[str, object]:
    argv = shlex.split(cmd)
    if any(PLACEHOLDER.search(tok) for tok in argv[1:]):
        return "skip", "a synopsis (placeholders), not an example"
    if argv[0] == "make":
        return "run", (["make", "-n", *argv[1:]], {0}, "")
    whole = len(argv) == 2 and argv[1] in COMPLETE
    if not whole and (len(argv) == 1 or len(argv) == 2 and not argv[1].startswith("-")
                      or len(argv) > 2 and argv[2].startswith("-")):
        # `jamrod`, `jamrod run`, `jamrod run --resume`: a name or an option in prose, no example
        return "run", ([*argv[:2], "--help"], {0}, "")
    sub = argv[1] if len(argv) > 1 else None
    if sub == "run":
        return "run", (with_steps(argv, STEPS_RUN), {0}, "")
    if sub == "sweep" and not {"--emit", "--collect"} & set(argv):
        return "run", (with_steps(argv, STEPS_SWEEP), {0}, "")
    if sub == "sweep" and "--collect" in argv:
        return "run", (argv, {0, 1}, "")
    return "run", (argv, {0}, "")


def with_steps(argv: list[str], steps: int) -> list[str]:
    """argv with --var steps=<steps> in place of any steps value it gives."""
    out, skip = [], False
    for k, tok in enumerate(argv):
        if skip:
            skip = False
            continue
        if tok == "--var" and k + 1 < len(argv) and argv[k + 1].startswith("steps="):
            skip = True
            continue
        if tok.startswith("--var=steps="):
            continue
        out.append(tok)
    return out + ["--var", f"steps={steps}"]


def run_folders(argv: list[str]) -> list[str]:
    """The runs/<name> folders a command reads (its arguments that name one)."""
    return [tok for tok in argv[2:] if re.fullmatch(r"runs/[^/\s]+/?", tok)]
