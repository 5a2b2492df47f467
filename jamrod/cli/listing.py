"""List the cases and sweeps in cases/ with their descriptions.

    jamrod list

A case is a cases/NAME.toml with a `description`; a sweep file has a `sweep` key (the case key it
sweeps) and a `base` case. defaults.toml, the base of every case, is not listed.
"""
from __future__ import annotations

import tomllib
from pathlib import Path


def add_arguments(parser) -> None:
    parser.add_argument("--cases-dir", metavar="DIR", help="folder of case files (default: the project's cases/)")


def entries(folder: Path) -> tuple[list[tuple[str, str]], list[tuple[str, str]]]:
    """([(case, description)], [(sweep, description)]) of the folder's .toml files, sorted by name.
    A file that is not valid TOML is listed with the parser's message as its description."""
    cases, sweeps = [], []
    for path in sorted(Path(folder).glob("*.toml")):
        if path.stem == "defaults":
            continue
        try:
            data = tomllib.loads(path.read_text())
        except (OSError, tomllib.TOMLDecodeError) as exc:
            cases.append((path.stem, f"(unreadable: {exc})"))
            continue
        text = str(data.get("description") or "")
        if "sweep" in data:
            values = data.get("values")
            count = f" over {len(values)} values" if isinstance(values, list) else ""
            what = f"{data['sweep']}{count} of {data.get('base', '?')}" + (", with k_eff twins" if data.get("keff") else "")
            sweeps.append((path.stem, f"{text} ({what})" if text else what))
        else:
            cases.append((path.stem, text))
    return cases, sweeps


def run(args) -> int:
    from ..paths import CASES_DIR

    cases, sweeps = entries(Path(args.cases_dir) if args.cases_dir else CASES_DIR)
    width = max((len(name) for name, _ in cases + sweeps), default=0)
    print("cases (jamrod run NAME):")
    for name, text in cases:
        print(f"  {name:<{width}}  {text}")
    print("sweeps (jamrod sweep NAME):")
    for name, text in sweeps:
        print(f"  {name:<{width}}  {text}")
    return 0
