"""Cost of the plugin's fixes inside a LIGGGHTS step. Not a test.

Prints ratios measured side by side in one run (best of REPEAT timings each):

* chain/kelvinvoigt: a bare chain (pair none) of 21 and 2,000 nodes with and
  without the fix -> cost per node-step and linearity in N; and the seed-size
  scene (21 core nodes + 126 beads, 3d_jammed) with and without the fix ->
  the fix's share of a plain LIGGGHTS step (target < 15%).
  With `sections yes` (core nodes as cross-sections): the extra cost per node-step.
* vacuum/contact: the same scene with the fix against plain pair gran, for
  the seed-size sleeve (126 beads) and a 10,002-bead sleeve (1,667 core
  nodes, 6 beads each) -> step-cost ratio (target <= 1.15).
* vacuum/membrane: its cost per bead-step at 21 and 1,668 core nodes and its ratio to the rest
  of the step (target <= 0.3), from the scene with the fix and with it twice at half pressure,
  kwall and cwall (same physics, so the rest of the step is the same work); the scene without
  it is timed too (its beads are not pressed: fewer contacts, a cheaper pair).

Two measures, side by side: LIGGGHTS' own "Loop time" (best of REPEAT runs;
wall clock on a shared 2-core machine jitters by ~10%), and, when valgrind is
installed, instructions executed in the time-step loop (callgrind, the run of
N steps minus the same deck with 0 steps), which repeat exactly.
Usage: .venv/bin/python bench/bench_fixes.py [--steps N] [--repeat R] [--isteps N] [--keep DIR]
"""
from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from jamrod.case import cases  # noqa: E402
from jamrod.deck import scene as decks  # noqa: E402
from jamrod.run import engine  # noqa: E402


def loop_time(deck_text: str, workdir: Path, repeat: int) -> float:
    """Best Loop time (s) of `repeat` runs of deck_text."""
    workdir.mkdir(parents=True, exist_ok=True)
    (workdir / "in.deck").write_text(deck_text)
    best = float("inf")
    for _ in range(repeat):
        proc = engine.run_liggghts("in.deck", workdir)
        if proc.returncode:
            raise SystemExit(f"{workdir}: {engine.error_message(workdir, proc)}")
        m = re.findall(r"Loop time of ([0-9.eE+-]+)", (workdir / "log.liggghts").read_text())
        best = min(best, float(m[-1]))
    return best


def loop_instructions(deck_text: str, workdir: Path, steps: int) -> float | None:
    """Instructions of `steps` time steps (callgrind: the deck with `steps` minus with 0); None without valgrind."""
    if shutil.which("valgrind") is None:
        return None
    workdir.mkdir(parents=True, exist_ok=True)
    (workdir / "in.deck").write_text(deck_text)
    counts = []
    for n in (steps, 0):
        cmd = ["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null", str(engine.find_launcher()),
               "-in", "in.deck", "-var", "steps", str(n), "-log", "none", "-screen", "none"]
        out = subprocess.run(cmd, cwd=workdir, capture_output=True, text=True).stderr
        m = re.search(r"Collected : (\d+)", out)
        if not m:
            raise SystemExit(f"{workdir}: callgrind gave no count:\n{out[-500:]}")
        counts.append(int(m.group(1)))
    return float(counts[0] - counts[1])


def bare_chain(n: int, steps: int, with_fix: bool, sections: bool = False) -> str:
    dx = 0.0075
    lines = ["units si", "atom_style sphere", "atom_modify map array sort 0 0", "boundary m m m",
             "newton off", "communicate single vel yes",
             f"region box block -0.01 {n * dx + 0.01} -0.01 0.01 -0.01 0.01 units box", "create_box 1 box",
             "pair_style none", "neighbor 0.001 nsq",
             f"lattice sc {dx}", f"region line block 0 {n - 1} 0 0 0 0 units lattice",
             "create_atoms 1 region line", "set type 1 diameter 0.01 density 900",
             "velocity all set 0 1e-3 0"]
    if with_fix:
        lines.append("fix core all chain/kelvinvoigt kbond 524 cbond 0.1 bend 2.45e-5 cbend 4e-9"
                     + (" sections yes" if sections else ""))
    lines += ["fix integ all nve", "timestep 5e-5", "thermo 0", f"variable steps index {steps}", "run ${steps}"]
    return "\n".join(lines) + "\n"


def scene(overrides: dict, steps: int, transform=None, warm: int = 0, case: str = "3d_jammed") -> str:
    """The 3d_jammed deck (uniform v = 1; or `case`), dumps off, thermo rare, optionally rewritten.

    With `warm` > 0 a first run of that many steps lets the sleeve settle into
    contact; the timed run (the last Loop time) follows it."""
    p = cases.load_case(case, dict(overrides))
    text = decks.render_case(p)
    text = re.sub(r"^dump .*$|^dump_modify .*$", "", text, flags=re.M)
    text = re.sub(r"^thermo_style custom .*$", "thermo_style custom step ke", text, flags=re.M)
    text = text.replace("variable steps index", f"variable steps index {steps} #")
    if warm:
        text = re.sub(r"^run \$\{steps\}", f"run {warm}\nrun ${{steps}}", text, flags=re.M)
    return transform(text) if transform else text


CHAIN_LINE = re.compile(r"^fix core core chain/kelvinvoigt .*$", re.M)


def two_half_chains(text: str) -> str:
    """Same physics, twice the chain work: two fixes, each with half of every coefficient."""
    halves = ("variable kbond_h equal v_kbond/2\nvariable cbond_h equal v_bond_damping/2\n"
              "variable EI_h equal v_bend_EI/2\nvariable cbend_h equal v_bend_damping/2\n")
    line = ("chain/kelvinvoigt kbond ${kbond_h} cbond ${cbond_h} bend ${EI_h} cbend ${cbend_h} rest ${dx}")
    return CHAIN_LINE.sub(halves + f"fix core core {line}\nfix core2 core {line}", text)


def plain_pair_at_full_vacuum(text: str) -> str:
    """Plain pair gran whose kn is k(1) = k_base (1 + gain) for bead contacts, no vacuum fix:
    at a uniform level 1 this is the same contact law, so the same trajectory."""
    k_base = float(re.search(r"^variable contact_k_base index (\S+)", text, re.M).group(1))
    gain = float(re.search(r"^variable vacuum_gain index (\S+)", text, re.M).group(1))
    text = re.sub(r"^variable contact_k_base index \S+", f"variable contact_k_base index {k_base * (1 + gain)!r}",
                  text, flags=re.M)
    return re.sub(r"^fix vac .*$", "", text, flags=re.M)


def without_membrane(text: str) -> str:
    """The same deck without fix vacuum/membrane (the beads are then unconfined: timed over
    a few hundred steps from the packing, they barely move, so the rest of the step is the same)."""
    return re.sub(r"^fix mem .*$", "", text, flags=re.M)


MEMBRANE_LINE = re.compile(r"^fix mem (\S+) vacuum/membrane (.*)$", re.M)


def two_half_membranes(text: str) -> str:
    """Same physics, twice the membrane work: two fixes, each with half the pressure, kwall and
    cwall (the radial force w p A + max(0, kwall s + cwall v) is linear in the three)."""
    halves = ("variable mem_p_h equal ${membrane_pressure}/2\nvariable mem_k_h equal ${membrane_kwall}/2\n"
              "variable mem_c_h equal ${membrane_cwall}/2\n")

    def halve(m: re.Match) -> str:
        args = m.group(2)
        for key, var in (("pressure", "mem_p_h"), ("kwall", "mem_k_h"), ("cwall", "mem_c_h")):
            args, n = re.subn(rf"\b{key} \S+", f"{key} ${{{var}}}", args)
            assert n == 1, f"membrane line without '{key}': {m.group(0)}"
        return (halves + f"fix mem {m.group(1)} vacuum/membrane {args}\n"
                + f"fix mem2 {m.group(1)} vacuum/membrane {args}")

    out, n = MEMBRANE_LINE.subn(halve, text)
    assert n == 1, "no 'fix mem' line in the deck"
    return out


def membrane_scene(n_core: int) -> dict:
    """3d_membrane_jammed stretched to n_core nodes at the same spacing and ring density."""
    return {"n_core": n_core, "core_length": (n_core - 1) * 0.0075, "sleeve_rings": round(23 * (n_core - 1) / 20) + 1}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--isteps", type=int, default=2000, help="steps counted by callgrind")
    ap.add_argument("--keep", type=Path, help="directory for the decks and work files (default: a new temporary one)")
    args = ap.parse_args(argv)
    tmp = args.keep or Path(tempfile.mkdtemp(prefix="jamrod-bench-fixes-"))

    print("chain/kelvinvoigt on a bare chain (pair none), per step:")
    per_node = {}
    for n in (21, 2000):
        t_with = loop_time(bare_chain(n, args.steps, True), tmp / f"chain{n}w", args.repeat)
        t_without = loop_time(bare_chain(n, args.steps, False), tmp / f"chain{n}o", args.repeat)
        cost = (t_with - t_without) / args.steps
        per_node[n] = cost / n
        print(f"  N = {n:5d}: {1e6 * t_with / args.steps:8.2f} us/step with fix, "
              f"{1e6 * t_without / args.steps:8.2f} without -> fix {1e9 * cost / n:6.1f} ns per node-step")
    print(f"  linearity: cost per node at N=2000 / at N=21 = {per_node[2000] / per_node[21]:.2f} "
          "(1 = linear; the N=21 figure carries fixed per-step overhead)")
    # sections yes: one forward communication of torques and one more pass over the edges
    t_sec = loop_time(bare_chain(2000, args.steps, True, sections=True), tmp / "chain2000s", args.repeat)
    t_plain = loop_time(bare_chain(2000, args.steps, True), tmp / "chain2000w", args.repeat)
    print(f"  sections yes, N = 2000: {1e9 * (t_sec - t_plain) / args.steps / 2000:6.1f} ns per node-step more, "
          f"whole step x {t_sec / t_plain:.3f}")

    t_one = loop_time(scene({}, args.steps), tmp / "seed_chain1", args.repeat)
    t_two = loop_time(scene({}, args.steps, two_half_chains), tmp / "seed_chain2", args.repeat)
    share = (t_two - t_one) / (2 * t_one - t_two)
    print(f"seed-size scene (21 core + 126 beads), {args.steps} steps: {t_one:.3f} s with the chain fix, "
          f"{t_two:.3f} s with it twice (half coefficients, same physics)")
    print(f"  chain fix / rest of the step: {100 * share:.1f}% wall clock (target < 15%)")
    i_one = loop_instructions(scene({}, args.isteps), tmp / "seed_chain1", args.isteps)
    if i_one is not None:
        i_two = loop_instructions(scene({}, args.isteps, two_half_chains), tmp / "seed_chain2", args.isteps)
        print(f"  chain fix / rest of the step: {100 * (i_two - i_one) / (2 * i_one - i_two):.1f}% of instructions "
              f"({args.isteps} steps, callgrind)")

    print("vacuum/contact against plain pair gran with kn = k(1) (identical trajectories at uniform v = 1),"
          " timed after the sleeve settled into contact:")
    for label, overrides, steps, warm in (("126 beads", {}, args.steps, 2000),
                                          ("10,002 beads", {"n_core": 1668, "core_length": 1667 * 0.0075},
                                           max(200, args.steps // 20), 1000)):
        tag = label.split()[0].replace(",", "")
        fix_deck = scene(overrides, steps, warm=warm)
        plain_deck = scene(overrides, steps, plain_pair_at_full_vacuum, warm=warm)
        t_fix = loop_time(fix_deck, tmp / f"vac{tag}_fix", args.repeat)
        t_plain = loop_time(plain_deck, tmp / f"vac{tag}_plain", args.repeat)
        print(f"  {label:>12}: {t_fix:.3f} s with fix, {t_plain:.3f} s plain over {steps} steps "
              f"-> ratio {t_fix / t_plain:.3f} wall clock (target <= 1.15)")
        isteps = args.isteps if tag == "126" else max(20, args.isteps // 50)
        i_fix = loop_instructions(fix_deck, tmp / f"vac{tag}_fix", isteps)
        if i_fix is not None:
            i_plain = loop_instructions(plain_deck, tmp / f"vac{tag}_plain", isteps)
            print(f"  {label:>12}: ratio {i_fix / i_plain:.3f} in instructions ({isteps} steps, callgrind)")
    print("vacuum/membrane (3d_membrane_jammed at 21 nodes / 144 beads and stretched to 1,668 nodes), fix cost per"
          " bead-step: the fix twice at half strength (same physics) minus once:")
    for n_core, steps in ((21, args.steps), (1668, max(200, args.steps // 20))):
        deck = scene(membrane_scene(n_core), steps, case="3d_membrane_jammed")
        t_fix = loop_time(deck, tmp / f"mem{n_core}_fix", args.repeat)
        t_two = loop_time(two_half_membranes(deck), tmp / f"mem{n_core}_two", args.repeat)
        t_none = loop_time(without_membrane(deck), tmp / f"mem{n_core}_none", args.repeat)
        n_beads = cases.load_case("3d_membrane_jammed", membrane_scene(n_core))["n_beads"]
        cost = t_two - t_fix
        print(f"  {n_core:5d} nodes, {n_beads:6d} beads: {t_fix:.3f} s with, {t_two:.3f} s twice at half strength, "
              f"{t_none:.3f} s without over {steps} steps -> {1e9 * cost / steps / n_beads:6.1f} ns per bead-step, "
              f"ratio to the rest of the step {cost / (t_fix - cost):.3f} (target <= 0.3); "
              f"step x {t_fix / t_none:.3f} of the scene without (fewer contacts there)")
        isteps = args.isteps if n_core == 21 else max(20, args.isteps // 50)
        i_fix = loop_instructions(deck, tmp / f"mem{n_core}_fix", isteps)  # -var steps overrides the deck's
        if i_fix is not None:
            i_two = loop_instructions(two_half_membranes(deck), tmp / f"mem{n_core}_two", isteps)
            cost = i_two - i_fix
            print(f"  {n_core:5d} nodes, {n_beads:6d} beads: {cost / isteps / n_beads:6.0f} instructions per bead-step, "
                  f"ratio to the rest of the step {cost / (i_fix - cost):.3f} in instructions ({isteps} steps, "
                  "callgrind; target <= 0.3)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
