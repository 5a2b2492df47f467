"""The repository's documentation stands on its own.

Checks over every tracked file (``git ls-files``, read from the working tree):

- no file cites a document outside the repository: the team's design notes by name
  (the model and verification notes, whose content is docs/model.md and docs/verification.md)
  or a path into a shared folder beside the checkout;
- no file carries issue-tracker history ("issue 7", "(issues 2 and 3)"): code and docs
  describe what is;
- every relative link in README.md and docs/*.md resolves to a file of the repository, and
  its #anchor, if any, to a heading of that file (GitHub's heading slugs);
- every quoted section of docs/model.md or docs/verification.md cited in code, tests or docs
  (`docs/model.md, "Clamp"`) is a heading of that page;
- every test that docs/verification.md or README.md names exists: a quoted `test_x.py` (or
  `tests/test_x.py`) is a file of tests/, a `test_x.py::test_y` a function of that file, and a bare
  `::test_y` or `test_y` a function of the file last named in the same paragraph or table row (of
  any test file when none is).

Reference: the file system and the pages' own headings. No tolerance: any hit fails, and the
message names the file, the line and the text. The patterns are checked first against
strings they must and must not match, so a pattern that matches nothing cannot pass silently.
"""
from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
THIS = Path(__file__).resolve().relative_to(ROOT).as_posix()

# Built from pieces so that this file does not match its own patterns.
OUTSIDE = re.compile("|".join([
    r"\b(?:MODEL|VERIFICATION|ARCHITECTURE|STYLE_EXAMPLES)\." + "md",
    r"\.\./+" + r"shared\b",
    r"/work/" + r"shared\b",
    r"\b" + "shared" + r"/design\b",
]))
HISTORY = re.compile(r"\bissues?\s+#?\d+(?:\s+and\s+#?\d+)?\b", re.IGNORECASE)
LINK = re.compile(r"(?<!!)\[[^\]\n]*\]\(([^)\s]+)\)")
SECTION_REF = re.compile(r"docs/(model|verification)\.md`?,?\s*((?:\"[^\"\n]+\"(?:,?\s*(?:and|to)?\s*)?)+)")
QUOTED = re.compile(r"\"([^\"\n]+)\"")
CODE = re.compile(r"`([^`\n]+)`")
TEST_FILE = re.compile(r"(?:tests/)?(test_\w+\.py)(?:::(test_\w+))?")
TEST_NAME = re.compile(r"(?:::)?(test_\w+)")


def tracked_text_files() -> dict[str, str]:
    out = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True).stdout
    files = {}
    for name in out.decode().split("\0"):
        path = ROOT / name
        if not name or name == THIS or not path.is_file():
            continue
        try:
            files[name] = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue  # binary (figures)
    return files


def slug(heading: str) -> str:
    """GitHub's anchor of a Markdown heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[`*]", "", heading.strip().lower())
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def headings(text: str) -> set[str]:
    return {m.group(1).strip() for m in re.finditer(r"^#{1,6}\s+(.+?)\s*#*\s*$", text, re.MULTILINE)
            if not m.group(0).startswith("#!")}


def hits(pattern: re.Pattern, files: dict[str, str]) -> list[str]:
    found = []
    for name, text in files.items():
        for number, line in enumerate(text.splitlines(), 1):
            m = pattern.search(line)
            if m:
                found.append(f"{name}:{number}: {m.group(0)!r} in {line.strip()[:120]!r}")
    return found


@pytest.fixture(scope="module")
def files() -> dict[str, str]:
    return tracked_text_files()


def test_patterns_catch_what_they_must():
    assert OUTSIDE.search("see " + "MODEL" + ".md, Clamp") and OUTSIDE.search("(VERIFICATION" + ".md section 3)")
    assert OUTSIDE.search("../" + "shared/design/x") and OUTSIDE.search("/work/" + "shared/design")
    assert not OUTSIDE.search("docs/model.md and docs/verification.md")
    word = "iss" + "ue"  # spelt in pieces so that this file does not hold what it scans for
    assert HISTORY.search(f"({word} 7)") and HISTORY.search(f"{word.title()} 8 asks") and HISTORY.search(f"{word}s 2 and 3")
    assert not HISTORY.search("the issue is the time step") and not HISTORY.search("tissue 3")
    assert slug("Core: Kelvin-Voigt bonds") == "core-kelvin-voigt-bonds"
    assert slug("`fix chain/kelvinvoigt`") == "fix-chainkelvinvoigt"
    refs = SECTION_REF.search('(docs/model.md, "Core: bending", "Clamp") and more')
    assert refs and QUOTED.findall(refs.group(2)) == ["Core: bending", "Clamp"]


def test_the_file_list_is_the_repository(files):
    # the scan must see the code, the tests and the docs, or it proves nothing
    for name in ("README.md", "src/rod_kernels.h", "docs/model.md", "docs/verification.md", "tests/deckkit.py"):
        assert name in files


def test_no_file_cites_a_document_outside_the_repository(files):
    found = hits(OUTSIDE, files)
    assert not found, "citations of files outside the repository:\n" + "\n".join(found)


def test_no_issue_history_remarks(files):
    found = hits(HISTORY, files)
    assert not found, "issue-number history remarks:\n" + "\n".join(found)


def test_relative_links_in_docs_resolve(files):
    broken, checked, anchored = [], 0, 0
    pages = [n for n in files if n == "README.md" or re.fullmatch(r"docs/[^/]+\.md", n)]
    assert "docs/model.md" in pages
    for name in pages:
        base = (ROOT / name).parent
        for number, line in enumerate(files[name].splitlines(), 1):
            for target in LINK.findall(line):
                if re.match(r"[a-z][a-z0-9+.-]*:", target):  # http:, https:, mailto:
                    continue
                checked += 1
                path_part, _, anchor = target.partition("#")
                path = (base / path_part).resolve() if path_part else (ROOT / name)
                if not path.exists() or ROOT not in path.parents and path != ROOT:
                    broken.append(f"{name}:{number}: {target} (no such file)")
                    continue
                if anchor and path.suffix == ".md":
                    anchored += 1
                    anchors = {slug(h) for h in headings(path.read_text(encoding="utf-8"))}
                    if anchor not in anchors:
                        broken.append(f"{name}:{number}: {target} (no heading with anchor #{anchor})")
    assert not broken, "broken links:\n" + "\n".join(broken)
    assert checked > 20 and anchored > 10  # the pages do link to each other: the scan saw them


def test_cited_sections_of_model_and_verification_exist(files):
    pages = {p: headings(files[f"docs/{p}.md"]) for p in ("model", "verification")}
    missing, cited = [], 0
    for name, text in files.items():
        for m in SECTION_REF.finditer(text):
            for section in QUOTED.findall(m.group(2)):
                cited += 1
                if section not in pages[m.group(1)]:
                    line = text.count("\n", 0, m.start()) + 1
                    missing.append(f"{name}:{line}: docs/{m.group(1)}.md has no section \"{section}\"")
    assert not missing, "citations of sections that do not exist:\n" + "\n".join(missing)
    assert cited > 10  # code and tests do cite sections: the pattern saw them


def named_tests(text: str) -> list[tuple[str | None, str | None, str]]:
    """(file, function or None, the quoted text) of every test a page names, in order. A block is a paragraph
    or a table row; within it a bare function name belongs to the file named last (None when none is)."""
    out = []
    for block in re.split(r"\n\s*\n|\n(?=\|)", text):
        current = None
        for quoted in CODE.findall(block):
            for word in re.split(r"[\s,()]+", quoted):
                m = TEST_FILE.fullmatch(word)
                if m:
                    current = m.group(1)
                    out.append((current, m.group(2), quoted))
                    continue
                m = TEST_NAME.fullmatch(word)
                if m:
                    out.append((current, m.group(1), quoted))
    return out


def functions_of(path: Path) -> set[str]:
    import ast
    return {n.name for n in ast.walk(ast.parse(path.read_text(encoding="utf-8")))
            if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef)) and n.name.startswith("test_")}


def test_the_test_name_scan_reads_files_rows_and_bare_names():
    text = ("| a | `test_x.py::test_one`, `::test_two` | b |\n| c | `tests/test_y.py` (every test) |\n\n"
            "Used by `tests/test_z.py`: `test_three` and `test_four`.\n\nAlone: `test_five`.")
    assert named_tests(text) == [
        ("test_x.py", "test_one", "test_x.py::test_one"), ("test_x.py", "test_two", "::test_two"),
        ("test_y.py", None, "tests/test_y.py"), ("test_z.py", None, "tests/test_z.py"),
        ("test_z.py", "test_three", "test_three"), ("test_z.py", "test_four", "test_four"),
        (None, "test_five", "test_five")]


# how many tests each page names at least (the verification page cites one per check, the README's results
# table one per headline result): fewer means the scan no longer sees them
NAMED_AT_LEAST = {"docs/verification.md": 20, "README.md": 5}


@pytest.mark.parametrize("page", sorted(NAMED_AT_LEAST))
def test_every_test_a_page_names_exists(files, page):
    tests_dir = ROOT / "tests"
    every = {f.name: functions_of(f) for f in tests_dir.glob("test_*.py")}
    names = named_tests(files[page])
    missing = []
    for file_name, function, quoted in names:
        if file_name is not None and file_name not in every:
            missing.append(f"`{quoted}`: no file tests/{file_name}")
        elif function and file_name is not None and function not in every[file_name]:
            missing.append(f"`{quoted}`: no function {function} in tests/{file_name}")
        elif function and file_name is None and not any(function in f for f in every.values()):
            missing.append(f"`{quoted}`: no test function {function} in tests/")
    assert not missing, f"{page} names tests that do not exist:\n" + "\n".join(missing)
    assert len(names) >= NAMED_AT_LEAST[page]  # the page does name tests: the scan saw them
