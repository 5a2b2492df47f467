#!/usr/bin/env python3
"""Mutation check of the C++ plugin: does the test suite notice a one-line change to the physics?

Each mutant is one textual change to one file of src/ (a sign, a factor, a dropped term, a branch forced
one way, an off-by-one window, a wrong rank's share). For each, a launcher is built with that change in a
work folder outside the tree (the mutated file recompiled, or every .cpp that includes a mutated header),
and the tests named for it run with JAMROD_LAUNCHER pointing at it: a failing test kills the mutant; a
mutant under which every test passes SURVIVED, a behaviour no test pins down. Before the mutants each test
selection runs against an unmutated launcher built the same way: a selection that fails there is reported
(CONTROL FAILS), not judged.

    make mutants                                  # every mutant of tests/mutants.toml
    .venv/bin/python tests/mutants.py tests/mutants.toml [--only NAME[,NAME...]] [--keep] [--list]

The file (TOML, read from the project's root):

    [[mutant]]
    name = "core-contact-mindlin-kt-halved"
    file = "src/fix_core_contact.cpp"
    find = "kt = 8.0 * pair[PAIR_G] * sq;"   # exact text, exactly once in the file
    replace = "kt = 4.0 * pair[PAIR_G] * sq;"
    tests = ["tests/test_core_contact_hertz.py::test_static_friction_stretch_is_the_pull_over_mindlins_stiffness"]
    why = "..."                                # optional: what the change means

One line per mutant, as each finishes: its name, `killed` or `SURVIVED` (or CONTROL FAILS, NOT BUILT),
the last line of pytest's report and the time. Exit status 0 when every mutant was killed, 1 when one
survived, a control failed or a mutant did not build, 2 on bad input. Objects are compiled with CXX,
CXXFLAGS and LIGGGHTS_INC (the Makefile's defaults, without -g). Run it under `nice`: every mutant is a
rebuild of one file and a relink, plus its tests.
"""
from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

CXX = os.environ.get("CXX", "mpicxx")
CXXFLAGS = os.environ.get(
    "CXXFLAGS", "-O2 -Wall -Wno-unused-parameter -std=c++11 -DOMPI_SKIP_MPICXX -DMPICH_SKIP_MPICXX").split()
INC = os.environ.get("LIGGGHTS_INC", "/usr/include/liggghts")
KEYS = ("name", "file", "find", "replace", "tests")
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.M)


def compile_one(src_dir: Path, cpp: Path, obj: Path) -> None:
    cmd = [CXX, *CXXFLAGS, "-isystem", INC, f"-I{src_dir}", "-c", str(cpp), "-o", str(obj)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode:
        raise RuntimeError(f"compile failed: {cpp.name}: {(r.stderr.strip().splitlines() or ['?'])[-1]}")


def link(objs, out: Path) -> None:
    r = subprocess.run([CXX, *map(str, objs), "-o", str(out), "-lliggghts"], capture_output=True, text=True)
    if r.returncode:
        raise RuntimeError(f"link failed: {(r.stderr.strip().splitlines() or ['?'])[-1]}")


def dependents(src: Path, changed: str) -> list[str]:
    """The .cpp files of src that are `changed` or include it, directly or through other headers."""
    includes = {f.name: set(INCLUDE.findall(f.read_text())) for f in src.iterdir() if f.suffix in (".cpp", ".h")}
    reach = {changed}
    grew = True
    while grew:
        grew = False
        for name, inc in includes.items():
            if name not in reach and inc & reach:
                reach.add(name)
                grew = True
    return sorted(n for n in reach if n.endswith(".cpp"))


def run_tests(launcher: Path, tests: list[str], root: Path) -> tuple[int, str, float]:
    env = dict(os.environ, JAMROD_LAUNCHER=str(launcher))
    py = root / ".venv" / "bin" / "python"
    t0 = time.time()
    r = subprocess.run([str(py if py.exists() else sys.executable), "-m", "pytest", "-q", "-x", "-p",
                        "no:cacheprovider", *tests], cwd=root, env=env, capture_output=True, text=True)
    last = (r.stdout.strip().splitlines() or ["no output"])[-1]
    return r.returncode, last, time.time() - t0


def load(path: Path, root: Path, only: str | None) -> list[dict]:
    try:
        spec = tomllib.loads(path.read_text())["mutant"]
    except (OSError, tomllib.TOMLDecodeError, KeyError) as exc:
        sys.exit(f"{path}: {exc}")
    names = [m.get("name") for m in spec]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        sys.exit(f"{path}: mutant names repeated: {', '.join(dup)}")
    if only:
        wanted = set(only.split(","))
        unknown = wanted - set(names)
        if unknown:
            sys.exit(f"{path}: no mutant named {', '.join(sorted(unknown))}")
        spec = [m for m in spec if m["name"] in wanted]
    for m in spec:
        missing = [k for k in KEYS if k not in m]
        if missing:
            sys.exit(f"{path}: mutant {m.get('name', '?')}: missing key(s) {', '.join(missing)}")
        n = (root / m["file"]).read_text().count(m["find"])
        if n != 1:
            sys.exit(f"{path}: mutant {m['name']}: `find` occurs {n} times in {m['file']} (must be once)")
        if m["find"] == m["replace"]:
            sys.exit(f"{path}: mutant {m['name']}: `replace` equals `find`")
    return spec


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("mutants", type=Path)
    ap.add_argument("--only", help="comma-separated names: run these mutants only")
    ap.add_argument("--keep", action="store_true", help="keep the work folder (printed)")
    ap.add_argument("--list", action="store_true", help="list the mutants and exit")
    a = ap.parse_args()
    root = Path.cwd()
    if not (root / "src").is_dir():
        sys.exit("run from the project's root (no src/ here)")
    spec = load(a.mutants, root, a.only)
    if a.list:
        for m in spec:
            print(f"{m['name']:<48} {m['file']}")
        return
    work = Path(tempfile.mkdtemp(prefix="jamrod-mutants-"))
    src = work / "src"
    shutil.copytree(root / "src", src)
    objs = {}
    print(f"building the control launcher in {work} ...", flush=True)
    for cpp in sorted(src.glob("*.cpp")):
        objs[cpp.name] = work / (cpp.stem + ".o")
        compile_one(src, cpp, objs[cpp.name])
    control = work / "control"
    link(objs.values(), control)

    controls, bad, counts = {}, False, {"killed": 0, "SURVIVED": 0, "other": 0}
    width = max(len(m["name"]) for m in spec) if spec else 4
    for m in spec:
        key = tuple(m["tests"])
        if key not in controls:
            controls[key] = run_tests(control, m["tests"], root)
        rc, last, _ = controls[key]
        if rc:
            verdict, note = "CONTROL FAILS", last
        else:
            mdir = work / m["name"]
            shutil.copytree(src, mdir / "src")
            changed = mdir / "src" / Path(m["file"]).name
            changed.write_text(changed.read_text().replace(m["find"], m["replace"]))
            o = dict(objs)
            try:
                for cpp in dependents(mdir / "src", changed.name):
                    o[cpp] = mdir / (Path(cpp).stem + ".o")
                    compile_one(mdir / "src", mdir / "src" / cpp, o[cpp])
                link(o.values(), mdir / "launcher")
            except RuntimeError as exc:
                verdict, note = "NOT BUILT", str(exc)
            else:
                rc, last, dt = run_tests(mdir / "launcher", m["tests"], root)
                verdict, note = ("killed" if rc else "SURVIVED"), f"{last} ({dt:.0f} s)"
            if not a.keep:
                shutil.rmtree(mdir, ignore_errors=True)
        counts[verdict if verdict in counts else "other"] += 1
        bad |= verdict != "killed"
        print(f"{m['name']:<{width}}  {verdict:<13}  {note}", flush=True)
    print(f"{len(spec)} mutants: {counts['killed']} killed, {counts['SURVIVED']} survived, "
          f"{counts['other']} not judged", flush=True)
    if a.keep:
        print("work folder:", work)
    else:
        shutil.rmtree(work, ignore_errors=True)
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
