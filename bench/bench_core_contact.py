"""Cost of fix core/contact inside a LIGGGHTS step. Not a test.

The membrane probe scene (3d_membrane_jammed: 21 core nodes, 144 beads) and the same scene
stretched to 1,668 core nodes (about 10,000 beads), each with the core contact added the way a
scene adds it (bead-core pairs excluded from the pair, the fix before the chain fix) and without
it (same exclusion, no fix: the beads barely move over the timed steps from their packing, so the
rest of the step is about the same work). Prints the fix's cost per bead-step and its ratio to the
rest of the step (target <= 0.3), for `law hooke/stiffness` (the scene's own kn, kt, gamman_abs,
gammat_abs, coefficientFriction) and `law hertz` (Young's moduli of a 5 MPa core and 2.5 GPa
beads). For hooke/stiffness also from the fix twice with half the bead-core kn, kt, gamman_abs and
gammat_abs (same physics: the force and the capped spring are linear in them, the cap mu |Fn|
halves with Fn), so the rest of the step is exactly the same work. Wall clock: best of REPEAT
runs (a shared 2-core machine jitters by ~10 %); when valgrind is installed, also instructions
of the timed run (callgrind, the deck with ISTEPS steps minus with 0 after the same warm-up:
exact on a loaded machine) for hooke/stiffness, its same-physics twin and the scene without.
Usage: .venv/bin/python bench/bench_core_contact.py [--steps N] [--repeat R] [--isteps N] [--keep DIR]
"""
from __future__ import annotations

import argparse
import re
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from jamrod.case import cases  # noqa: E402
from jamrod.deck import scene as render  # noqa: E402
from bench_fixes import loop_instructions, loop_time  # noqa: E402  (a deck's loop cost over repeats)

HERTZ_PROPS = ("fix m_Y all property/global youngsModulus peratomtype 5e6 2.5e9 2.5e9\n"
               "fix m_nu all property/global poissonsRatio peratomtype 0.45 0.35 0.35\n"
               "fix m_e all property/global coefficientRestitution peratomtypepair 3 "
               + " ".join(["0.5"] * 9) + "\n")


def scene(n_core: int, steps: int, warm: int, contact: str | None) -> tuple[str, int]:
    """3d_membrane_jammed at n_core nodes (same spacing and ring density), dumps off; `contact`
    None (no core contact) or the law name. Returns the deck and its bead count."""
    # sleeve_gap 1e-5 m: the packing starts on the core's surface, so the membrane presses every
    # bead onto it within the warm-up (from the 0.5 mm gap of the case it takes ~3000 steps); the
    # vacuum ramps in over 5 ms (200 steps) instead of 0.5 s, so it holds them there
    over = {"n_core": n_core, "core_length": (n_core - 1) * 0.0075,
            "sleeve_rings": round(23 * (n_core - 1) / 20) + 1, "sleeve_gap": 1e-5, "vacuum_ramp_time": 0.005}
    p = cases.load_case("3d_membrane_jammed", over)
    text = render.render_case(p)
    text = re.sub(r"^dump .*$|^dump_modify .*$", "", text, flags=re.M)
    text = re.sub(r"^thermo_style custom .*$", "thermo_style custom step ke" + (" f_cc[1]" if contact else ""),
                  text, flags=re.M)
    text = text.replace("variable steps index", f"variable steps index {steps} #")
    text = re.sub(r"^run \$\{steps\}", f"run {warm}\nrun ${{steps}}", text, flags=re.M)
    text = re.sub(r"^(neigh_modify delay 0 exclude type 1 1)", r"\1 exclude type 1 2", text, flags=re.M)
    if contact:
        line = (f"fix cc beads core/contact core core radius {p['core_radius']!r} law {contact} "
                "tangential history\n")
        if contact == "hertz":
            line = HERTZ_PROPS + line
        text = re.sub(r"^(fix core core chain/kelvinvoigt )", line.replace("\\", "\\\\") + r"\1", text,
                      count=1, flags=re.M)
    return text, p["n_beads"]


MATERIAL_LINE = re.compile(r"^fix (\S+) all property/global (kn|kt|gamman_abs|gammat_abs) peratomtypepair 3 (.*)$",
                           re.M)
CC_LINE = re.compile(r"^fix cc beads core/contact (.*)$", re.M)


def two_half_core_contacts(text: str) -> str:
    """Same physics, twice the core contact's work: bead-core (types 1-2, 2-1) kn, kt, gamman_abs,
    gammat_abs halved and a second fix core/contact (the pair excludes bead-core pairs)."""
    def halve(m: re.Match) -> str:
        values = m.group(3).split("#")[0].split()
        name = f"cc_half_{m.group(2)}"
        line = f"variable {name} equal {values[1]}/2\n"
        values[1] = values[3] = f"${{{name}}}"
        return line + f"fix {m.group(1)} all property/global {m.group(2)} peratomtypepair 3 " + " ".join(values)

    text, n = MATERIAL_LINE.subn(halve, text)
    assert n == 4, f"expected the 4 hooke/stiffness material lines, found {n}"
    text, n = CC_LINE.subn(lambda m: m.group(0) + "\nfix cc2 beads core/contact " + m.group(1), text)
    assert n == 1, "no 'fix cc' line in the deck"
    return text


def instruction_ratios(isteps: int, tmp: Path) -> None:
    """hooke/stiffness: the fix's instructions against the rest of the step, from the fix once
    against the scene without it and against the fix twice at half stiffness (same physics)."""
    for n_core, steps, warm in ((21, isteps, 1000), (1668, max(20, isteps // 25), 300)):
        base, n_beads = scene(n_core, steps, warm, None)
        deck, _ = scene(n_core, steps, warm, "hooke/stiffness")
        i_none = loop_instructions(base, tmp / f"i{n_core}_none", steps)
        if i_none is None:
            return
        i_with = loop_instructions(deck, tmp / f"i{n_core}_hooke", steps)
        i_two = loop_instructions(two_half_core_contacts(deck), tmp / f"i{n_core}_hooke2", steps)
        extra = i_two - i_with
        print(f"  {n_core:5d} nodes, {n_beads:6d} beads, hooke/stiffness, instructions ({warm} + {steps} steps, "
              f"callgrind): {extra / steps / n_beads:6.0f} per bead-step and ratio {extra / (i_with - extra):.3f} from "
              f"the fix twice (target <= 0.3); {(i_with - i_none) / i_none:.3f} against the scene without")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=4000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--isteps", type=int, default=1000,
                    help="steps counted by callgrind at 144 beads (1/25 of them at 11,508, after 300 warm-up steps)")
    ap.add_argument("--keep", type=Path, help="directory for the decks and work files (default: a new temporary one)")
    args = ap.parse_args(argv)
    tmp = args.keep or Path(tempfile.mkdtemp(prefix="jamrod-bench-core-contact-"))
    print("fix core/contact: cost per bead-step = (with - without) / (steps x beads); ratio to the rest of the step")
    for n_core, steps, warm in ((21, args.steps, 1000), (1668, max(100, args.steps // 20), 1000)):
        base, n_beads = scene(n_core, steps, warm, None)
        t_none = loop_time(base, tmp / f"n{n_core}_none", args.repeat)
        for law in ("hooke/stiffness", "hertz"):
            deck, _ = scene(n_core, steps, warm, law)
            t_with = loop_time(deck, tmp / f"n{n_core}_{law.split('/')[0]}", args.repeat)
            cost = (t_with - t_none) / steps / n_beads
            log = (tmp / f"n{n_core}_{law.split('/')[0]}" / "log.liggghts").read_text().split()
            touching = float(log[len(log) - 1 - log[::-1].index("Loop") - 1])  # f_cc[1] of the last thermo line
            print(f"  {n_core:5d} nodes, {n_beads:6d} beads, {law:15s}: {t_with:.3f} s with, {t_none:.3f} s "
                  f"without over {steps} steps -> {1e9 * cost:6.1f} ns per bead-step, "
                  f"ratio {(t_with - t_none) / t_none:.3f} (target <= 0.3); {touching:.0f} beads on the core")
            if law == "hooke/stiffness":
                t_two = loop_time(two_half_core_contacts(deck), tmp / f"n{n_core}_hooke2", args.repeat)
                extra = t_two - t_with
                print(f"  {'':5s}        {'':6s}        {'(same physics)':15s}: {t_two:.3f} s with the fix twice at half "
                      f"stiffness -> {1e9 * extra / steps / n_beads:6.1f} ns per bead-step, ratio "
                      f"{extra / (t_with - extra):.3f} (target <= 0.3)")
    instruction_ratios(args.isteps, tmp)
    print(f"(work files in {tmp})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
