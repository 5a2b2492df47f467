"""Every cited docs section exists, on every page, and the fix pages' links resolve.

Code, tests, case files and docs cite pages by quoted heading (`docs/bag.md, "Chambers"`); this checks
such citations for every page of docs/ (docs/model.md and docs/verification.md are also checked by
tests/test_docs.py), and that every relative link of docs/fixes/*.md reaches a file and, with an
#anchor, a heading of it (GitHub's slugs). Reference: the pages' own headings and the file system; no
tolerance: a miss fails, naming the file, the line and the citation.
"""
from __future__ import annotations

import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
THIS = Path(__file__).resolve().relative_to(ROOT).as_posix()
# docs/page.md "A" or docs/page.md, "A", "B" and "C" (a quoted heading after the page)
CITATION = re.compile(r"docs/((?:fixes/)?[a-z_]+)\.md`?,?\s*((?:\"[^\"\n]+\"(?:,?\s*(?:and|to)?\s*)?)+)")
QUOTED = re.compile(r"\"([^\"\n]+)\"")
LINK = re.compile(r"(?<!!)\[[^\]\n]*\]\(([^)\s]+)\)")


def headings(text: str) -> set[str]:
    return {m.group(1).strip() for m in re.finditer(r"^#{1,6}\s+(.+?)\s*#*\s*$", text, re.MULTILINE)}


def slug(heading: str) -> str:
    text = re.sub(r"[`*]", "", heading.strip().lower())
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def tracked() -> dict[str, str]:
    names = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True).stdout
    files = {}
    for name in names.decode().split("\0"):
        path = ROOT / name
        if name and name != THIS and path.is_file():
            try:
                files[name] = path.read_text(encoding="utf-8")
            except UnicodeDecodeError:
                continue
    return files


def test_the_patterns_match_what_they_must():
    m = CITATION.search('(docs/bag.md, "Chambers" and "Time step")')
    assert m and m.group(1) == "bag" and QUOTED.findall(m.group(2)) == ["Chambers", "Time step"]
    assert CITATION.search('see docs/runs.md "Stopping when settled"').group(1) == "runs"
    assert slug("Restart, fix_modify, output, run start/stop, minimize info") == \
        "restart-fix_modify-output-run-startstop-minimize-info"


def test_every_cited_section_is_a_heading_of_its_page():
    files = tracked()
    missing, cited = [], 0
    for name, text in files.items():
        for m in CITATION.finditer(text):
            page = f"docs/{m.group(1)}.md"
            if page not in files:
                continue  # a key quoted after a file name (`docs/bag.md"), "key"`), not a citation
            for section in QUOTED.findall(m.group(2)):
                if not re.match(r"[A-Z]", section):
                    continue  # quoted keys and values, not headings
                cited += 1
                if section not in headings(files[page]):
                    line = text.count("\n", 0, m.start()) + 1
                    missing.append(f"{name}:{line}: {page} has no section \"{section}\"")
    assert not missing, "citations of sections that do not exist:\n" + "\n".join(missing)
    assert cited > 30  # the code and the docs do cite sections of many pages


def test_links_of_the_fix_pages_resolve():
    broken, checked = [], 0
    for page in sorted((ROOT / "docs" / "fixes").glob("*.md")):
        for number, line in enumerate(page.read_text().splitlines(), 1):
            for target in LINK.findall(line):
                if re.match(r"[a-z][a-z0-9+.-]*:", target):
                    continue
                checked += 1
                path_part, _, anchor = target.partition("#")
                path = (page.parent / path_part).resolve() if path_part else page
                where = f"{page.relative_to(ROOT)}:{number}: {target}"
                if not path.is_file():
                    broken.append(where + " (no such file)")
                elif anchor and anchor not in {slug(h) for h in headings(path.read_text())}:
                    broken.append(where + f" (no heading with anchor #{anchor})")
    assert not broken, "broken links:\n" + "\n".join(broken)
    assert checked > 40
