"""Every style of the plugin has its reference page in docs/fixes/, and the page matches the code.

For each `FixStyle(name, Class)` in src/*.h the page
docs/fixes/<name with '/' as '_'>.md must exist, have the sections of a LAMMPS manual page, name in
its Syntax section every keyword the fix's parser accepts, and give the global vector's length the
fix sets; each run style the launcher registers has its page docs/fixes/run_style_<name>.md. Reference: the
parser itself in src/ (src/fix_args.h): each fix lists its keywords once, in its `args.unknown("a, b, c")`
call (the list its "unknown keyword" error shows a user), and that list must be exactly the keywords its
parse loop accepts (`args.is("k")`, and the level zones' `level`, `region`, `tag` where it hands them to
VacuumZones::parse); the vector's length is the fix's `set_global_outputs(this, SCALAR, N, ...)` or
`size_vector = N`. No tolerance: a missing page, section or keyword fails, naming the page and what is missing.
"""
from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"
PAGES = ROOT / "docs" / "fixes"
SECTIONS = ["Syntax", "Examples", "Description", "Restart, fix_modify, output, run start/stop, minimize info",
            "Restrictions", "Related commands", "Default"]
STYLE = re.compile(r"^FixStyle\(([\w/]+),(\w+)\)", re.MULTILINE)
# the fix's keyword list: args.unknown("a, b, c") (after joining split string literals)
UNKNOWN = re.compile(r'\bargs\.unknown\(\s*"([^"]*)"\s*\)')
ACCEPTED = re.compile(r'\bargs\.is\("([^"]+)"\)')
ZONES_PARSE = re.compile(r"\bzones(->|\.)parse\(")
ZONE_KEYWORDS = re.compile(r'strcmp\(key, "(\w+)"\)')  # VacuumZones::parse (src/vacuum_zones.cpp)
SIZE_VECTOR = re.compile(r"\bsize_vector = (\d+);|\bset_global_outputs\(this, -?\d+, (\d+),")
RUN_STYLE = re.compile(r'add_integrate_style\("([\w/]+)"')


def styles() -> dict[str, Path]:
    """Fix style name -> its .cpp file."""
    found = {}
    for header in sorted(SRC.glob("fix_*.h")):
        for name, _ in STYLE.findall(header.read_text()):
            found[name] = header.with_suffix(".cpp")
    return found


def source(path: Path) -> str:
    """The file with adjacent C string literals joined ("a" "b" -> "ab")."""
    return re.sub(r'"\s*\n\s*"', "", path.read_text())


def page_of(style: str) -> Path:
    return PAGES / (style.replace("/", "_") + ".md")


def section(text: str, title: str) -> str:
    m = re.search(rf"^## {re.escape(title)}\n(.*?)(?=^## |\Z)", text, re.MULTILINE | re.DOTALL)
    return m.group(1) if m else ""


def parser_keywords(cpp: Path) -> set[str]:
    """The keywords the fix lists in its unknown-keyword error."""
    words = set()
    for listed in UNKNOWN.findall(source(cpp)):
        words.update(w.strip() for w in listed.split(","))
    return words


def accepted_keywords(cpp: Path) -> set[str]:
    """The keywords the fix's parse loop takes: its own and, where it hands words to them, the zones'."""
    text = source(cpp)
    words = set(ACCEPTED.findall(text))
    if ZONES_PARSE.search(text):
        words |= set(ZONE_KEYWORDS.findall(source(SRC / "vacuum_zones.cpp")))
    return words


def vector_sizes(cpp: Path) -> list[int]:
    """The global vector's length as the constructor sets it (0: none)."""
    return [int(a or b) for a, b in SIZE_VECTOR.findall(source(cpp))]


def test_the_scan_sees_the_plugin():
    # the patterns must find the styles and their keyword lists, or the tests below prove nothing
    found = styles()
    assert {"chain/kelvinvoigt", "vacuum/contact", "membrane/bag", "settle/stop"} <= set(found)
    assert len(found) >= 10
    assert {"kbond", "cbond", "sections"} <= parser_keywords(found["chain/kelvinvoigt"])
    assert {"youngs", "tip_cap", "region"} <= parser_keywords(found["membrane/bag"])
    assert {"youngs", "tip_cap", "level", "region", "tag"} <= accepted_keywords(found["membrane/bag"])  # zones'
    assert UNKNOWN.search('args.unknown("alpha, torque");')
    assert vector_sizes(found["membrane/bag"]) == [8] and vector_sizes(found["settle/stop"]) == [5]
    assert vector_sizes(found["damping/local"]) == [0]


@pytest.mark.parametrize("style", sorted(styles()))
def test_every_fix_has_a_page_with_the_manual_sections(style):
    page = page_of(style)
    assert page.is_file(), f"fix {style}: no page {page.relative_to(ROOT)}"
    text = page.read_text()
    assert text.startswith(f"# fix {style}\n"), f"{page.name}: the title must be '# fix {style}'"
    missing = [s for s in SECTIONS if not section(text, s).strip()]
    assert not missing, f"{page.name}: missing or empty sections {missing}"


@pytest.mark.parametrize("style", sorted(styles()))
def test_the_syntax_names_every_keyword_of_the_parser(style):
    cpp = styles()[style]
    words = parser_keywords(cpp)
    assert words, f"{cpp.name}: no args.unknown(...) keyword list found"
    accepted = accepted_keywords(cpp)
    assert words == accepted, (f"{cpp.name}: the unknown-keyword list and the parser differ: listed only "
                               f"{sorted(words - accepted)}, accepted only {sorted(accepted - words)}")
    syntax = section(page_of(style).read_text(), "Syntax")
    missing = sorted(w for w in words if f"`{w}" not in syntax and not re.search(rf"\b{w} [A-Z]", syntax))
    assert not missing, f"{page_of(style).name}: the Syntax section does not name {missing} ({cpp.name} accepts them)"


@pytest.mark.parametrize("style", sorted(styles()))
def test_the_page_gives_the_vector_length_of_the_code(style):
    cpp = styles()[style]
    sizes = [n for n in vector_sizes(cpp) if n > 0]
    text = page_of(style).read_text()
    if not sizes:
        assert "global vector" not in text, f"{page_of(style).name}: {cpp.name} has no global vector"
        return
    assert f"global vector of {sizes[0]}" in text, \
        f"{page_of(style).name}: the fix's global vector has {sizes[0]} values ({cpp.name}: size_vector)"


def test_every_run_style_has_its_page():
    registered = sorted({name for f in SRC.glob("*.cpp") for name in RUN_STYLE.findall(f.read_text())})
    assert "verlet/settle" in registered  # the pattern sees the registration
    for name in registered:
        page = PAGES / ("run_style_" + name.replace("/", "_") + ".md")
        assert page.is_file(), f"run_style {name}: no page {page.relative_to(ROOT)}"
        text = page.read_text()
        assert text.startswith(f"# run_style {name}\n"), f"{page.name}: the title must be '# run_style {name}'"
        missing = [s for s in SECTIONS if not section(text, s).strip()]
        assert not missing, f"{page.name}: missing or empty sections {missing}"
