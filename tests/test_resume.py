"""Resumable runs: restart files, `jamrod run --resume`, interruption (jamrod/run/resume.py, fix restart/verlet).

The reference of every comparison is the same run left uninterrupted, with the same restart
cadence. fix restart/verlet puts the force, torque and spin of the restart's step back at the
resumed run's set-up, so the resumed steps are the uninterrupted ones: the core alone (no
neighbour list, the same sums in the same order) is compared byte for byte; the sleeve, whose
neighbour list is rebuilt at the seam, to one unit of the dump's 6th significant digit.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from jamrod.case import cases
from jamrod.deck import scene as render
from jamrod.run import engine, resume, runner
from postproc import dump, log
from postproc.errors import UserError

# core alone: 20000 steps of 2e-4 s (~2 s wall), a frame every 100 steps, a restart every 2000
CORE = {"duration": 4.0, "dt": 2.0e-4, "dump_interval": 0.02, "restart_interval": 0.4, "thermo_count": 200}
# the killed run: 80000 steps, so that the kill lands between step 7000 and the end on a fast machine too
# (20000 steps of the bare core run in ~0.4 s)
LONG = dict(CORE, duration=16.0)
LONG_STEPS = 80000
# a tiny 3-D sleeve: 5 nodes, 3 rings of 6 beads on the ground, 600 steps, a restart every 100
SLEEVE = {"n_core": 5, "sleeve_rings": 3, "duration": 0.03, "dump_interval": 5.0e-4, "restart_interval": 5.0e-3,
          "thermo_count": 60}


@pytest.fixture(scope="module")
def launcher_or_skip(launcher):
    # the name is kept for the tests that ask for it: a launcher that is not built fails them (conftest's
    # fixture), it never skips them
    return launcher


def _kill_when(cmd: list[str], run_dir: Path, step: int, timeout: float = 60) -> None:
    """Start `cmd` in its own process group; SIGKILL the group once the log shows `step`."""
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
    t0 = time.time()
    try:
        while time.time() - t0 < timeout:
            table = log.thermo(run_dir / "log.liggghts")
            if len(table) and int(table["Step"].max()) >= step:
                break
            if proc.poll() is not None:
                pytest.fail(f"the run ended (code {proc.returncode}) before step {step}: cannot interrupt it")
            time.sleep(0.02)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def _jamrod(*args: str) -> list[str]:
    return [sys.executable, "-m", "jamrod", *args]


def _set(ov: dict) -> list[str]:
    out = []
    for k, v in ov.items():
        out += ["--set", f"{k}={v!r}"]
    return out


def _atom_lines(path: Path) -> list[str]:
    """The dump without its box lines: the shrink-wrapped box of a frame is the one of the last
    re-neighbouring, and the resumed run re-neighbours (re-fits the box) at its set-up."""
    lines = path.read_text().splitlines()
    skip = {i + k for i, ln in enumerate(lines) if ln.startswith("ITEM: BOX BOUNDS") for k in range(4)}
    return [ln for i, ln in enumerate(lines) if i not in skip]


def _frames(path: Path) -> list[int]:
    return [s for s, _ in resume.frame_offsets(path)]


@pytest.mark.liggghts
def test_sigkill_then_resume_equals_the_uninterrupted_run(tmp_path, launcher_or_skip):
    """Kill -9 between restarts, resume: dump atoms and thermo byte-identical to an uninterrupted run.

    Tolerance: none (the same operations in the same order, fix restart/verlet carrying
    Verlet's state); every dump frame once, in step order; summary equal.
    """
    full = runner.run_case("core_only", LONG, run_dir=tmp_path / "full", quiet=True, plot=False)
    assert full["status"] == "ok"
    cut = tmp_path / "cut"
    _kill_when(_jamrod("run", "core_only", *_set(LONG), "-o", str(cut)), cut, step=7000)
    info = json.loads((cut / "run.json").read_text())
    assert info["status"] == "running" and info["pid"] > 0  # jamrod itself was killed: the folder says how far
    assert 7000 <= resume.last_step_seen(cut, "log.liggghts") < LONG_STEPS
    restarts = resume.restart_files(cut)
    assert restarts

    assert subprocess.run(_jamrod("run", "core_only", "--resume", str(cut)), capture_output=True,
                          text=True).returncode == 0, (cut / "liggghts.stdout").read_text()[-2000:]
    out = json.loads((cut / "run.json").read_text())
    assert out["status"] == "ok" and len(out["resumed_from"]) == 1 and out["resumed_from"][0] in restarts
    assert len(resume.restart_files(cut)) == resume.KEEP_RESTARTS  # the older ones pruned
    steps = _frames(cut / "dump.atoms")
    assert steps == sorted(set(steps)) == list(range(0, LONG_STEPS + 1, 100))  # every frame once
    assert _atom_lines(cut / "dump.atoms") == _atom_lines(tmp_path / "full" / "dump.atoms")
    a, b = log.thermo(tmp_path / "full" / "log.liggghts"), log.thermo(cut / "log.liggghts")
    assert list(a["Step"]) == list(b["Step"]) and np.array_equal(a.to_numpy(), b.to_numpy())
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (tmp_path / "full", cut))
    assert sa["tip_y_mean_last"] == sb["tip_y_mean_last"]


@pytest.mark.liggghts
def test_without_the_restored_forces_the_seam_shows(tmp_path, launcher_or_skip):
    """Control: the same resume without fix restart/verlet is not round-off (dashpots see v(S), not v(S-1/2)).

    The first half kick after the seam differs by c a dt^2 / (4 m) per dashpot: over the
    following 19800 steps the damped core's dump differs from the uninterrupted one by more than
    its printing resolution (1e-7 m), while with the fix it is identical (test above).
    """
    p = cases.load_case("core_only", CORE)
    full = tmp_path / "full"
    runner.run_case(p, run_dir=full, quiet=True, plot=False, analyze=False)
    part = tmp_path / "part"
    render.write_case(p, part)
    engine.run_liggghts("in.deck", part, variables={"steps": 2000})
    resume.prepare(part, 2000)
    text = render.render_case(p, resume={"restart": "restart.2000", "step": 2000, "log": "log.liggghts"})
    assert "restart/verlet" in text
    (part / "in.resume").write_text("\n".join(ln for ln in text.splitlines() if "restart/verlet" not in ln))
    assert engine.run_liggghts("in.resume", part, log=None).returncode == 0
    x_full = dump.read_dump(full / "dump.atoms").positions
    x_part = dump.read_dump(part / "dump.atoms").positions
    assert x_full.shape == x_part.shape
    assert np.abs(x_full - x_part).max() > 5e-8


@pytest.mark.liggghts
def test_sleeve_resume_matches_to_print_precision(tmp_path, launcher_or_skip):
    """3-D sleeve with contacts, ground and guard: killed, resumed; every frame once and equal.

    Tolerance: one unit in the dump's 6th significant digit (|dx| <= 1e-5 |x| + 1e-12 m): the
    neighbour list rebuilt at the seam reorders the contact sums (round-off), printed at %g.
    """
    ov = dict(SLEEVE)
    full = runner.run_case("3d_jammed", ov, run_dir=tmp_path / "full", quiet=True, plot=False, analyze=False)
    assert full["status"] == "ok"
    p = cases.load_case("3d_jammed", ov)
    part = tmp_path / "part"
    render.write_case(p, part)
    engine.run_liggghts("in.deck", part, variables={"steps": 350})  # stands for a run killed at step 350
    (part / "run.json").write_text(json.dumps({"case": p.case, "status": "running", "overrides": ov}))
    info = runner.run_case(p, run_dir=part, quiet=True, plot=False, analyze=False, resume=True)
    assert info["status"] == "ok" and info["resumed_from"] == [300]  # the newest restart before the last frame (350)
    steps = _frames(part / "dump.atoms")
    assert steps == list(range(0, p.steps + 1, p.dump_every))
    a = dump.read_dump(tmp_path / "full" / "dump.atoms").positions
    b = dump.read_dump(part / "dump.atoms").positions
    assert np.all(np.abs(a - b) <= 1e-5 * np.abs(a) + 1e-12)


@pytest.mark.liggghts
@pytest.mark.parametrize("mode, peak, rate", [("force", 0.005, 0.05), ("displacement", 0.01, 0.1)])
def test_load_protocol_resumes_mid_cycle(tmp_path, launcher_or_skip, mode, peak, rate):
    """A load -> unload cycle (fix load/cycle: its reference position and work in the restart) resumed at
    step 600 of 1500, mid-loading: every thermo column, the load's deflection, force and work included,
    equal to the uninterrupted run's in every printed digit (exact: no neighbour list)."""
    ov = {"load_mode": mode, "load_max": peak, "load_rate": rate, "tip_force_start": 0.05, "load_hold": 0.05,
          "tip_force": [0.0, 0.0, 0.0],
          "dump_interval": 0.01, "restart_interval": 0.04, "thermo_count": 150}
    p = cases.load_case("core_only", ov)
    assert p.load_protocol and p.steps == 1500
    full = runner.run_case(p, run_dir=tmp_path / "full", quiet=True, plot=False, analyze=False, force=True)
    assert full["status"] == "ok", full["message"]
    _stand_in_for_a_kill(p, tmp_path / "part", 800)
    info = runner.run_case(p, run_dir=tmp_path / "part", quiet=True, plot=False, analyze=False, resume=True, force=True)
    assert info["status"] == "ok" and info["resumed_from"] == [600]
    a, b = log.thermo(tmp_path / "full" / "log.liggghts"), log.thermo(tmp_path / "part" / "log.liggghts")
    load = [c for c in a.columns if c.startswith("load")]
    assert len(load) == 3 and np.abs(a[load].to_numpy()).max() > 0  # the protocol's columns are there and move
    assert list(a.columns) == list(b.columns) and np.array_equal(a.to_numpy(), b.to_numpy())


@pytest.mark.liggghts
def test_sigint_stops_cleanly_and_says_interrupted(tmp_path, launcher_or_skip):
    """SIGINT to jamrod: LIGGGHTS stopped, summary.json says interrupted, the dump's frames whole; resumable."""
    run_dir = tmp_path / "r"
    ov = dict(CORE, duration=8.0)
    # jamrod as started from a terminal: SIGINT at its default, whatever the test runner inherited (a
    # shell's background job ignores SIGINT, and Python keeps an ignored SIGINT ignored)
    proc = subprocess.Popen(_jamrod("run", "core_only", *_set(ov), "-o", str(run_dir)),
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    t0 = time.time()
    while time.time() - t0 < 60:
        table = log.thermo(run_dir / "log.liggghts")
        if len(table) and int(table["Step"].max()) >= 10000:
            break
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode == 1, out
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "interrupted" and "--resume" in summary["message"]
    traj = dump.read_dump(run_dir / "dump.atoms")  # whole frames (a cut last frame would warn and be dropped)
    assert traj.n_frames == len(_frames(run_dir / "dump.atoms"))
    with pytest.raises(ProcessLookupError):  # LIGGGHTS (its pid in run.json) stopped and reaped
        os.kill(json.loads((run_dir / "run.json").read_text())["pid"], 0)
    info = runner.run_case("core_only", ov, run_dir=run_dir, quiet=True, plot=False, analyze=False, resume=True)
    assert info["status"] == "ok" and _frames(run_dir / "dump.atoms") == list(range(0, 40001, 100))


@pytest.mark.liggghts
def test_resume_errors_name_the_problem(tmp_path, launcher_or_skip):
    """Not a run folder; a case changed since (the keys named); a finished run is left alone."""
    (tmp_path / "junk").mkdir()
    with pytest.raises(UserError, match="not a run folder"):
        runner.run_case("core_only", CORE, run_dir=tmp_path / "junk", resume=True, quiet=True)
    with pytest.raises(UserError, match="no such run folder"):
        runner.run_case("core_only", CORE, run_dir=tmp_path / "nothing", resume=True, quiet=True)
    done = runner.run_case("core_only", dict(CORE, duration=0.8), run_dir=tmp_path / "r", quiet=True,
                           plot=False, analyze=False)
    with pytest.raises(UserError, match=r"case changed since the run \(keys .*dt \(0\.0002 -> 0\.0001\)"):
        runner.run_case("core_only", dict(CORE, duration=0.8, dt=1.0e-4), run_dir=tmp_path / "r", resume=True,
                        quiet=True)
    before = (tmp_path / "r" / "dump.atoms").stat().st_mtime_ns
    again = runner.run_case("core_only", dict(CORE, duration=0.8), run_dir=tmp_path / "r", resume=True, quiet=True)
    assert again["status"] == done["status"] == "ok"
    assert (tmp_path / "r" / "dump.atoms").stat().st_mtime_ns == before


def _stand_in_for_a_kill(p, folder: Path, steps: int) -> None:
    """The fresh deck run to `steps` only: the folder of a run killed there (restarts, dump, log)."""
    render.write_case(p, folder)
    assert engine.run_liggghts("in.deck", folder, variables={"steps": steps}).returncode == 0
    (folder / "run.json").write_text(json.dumps({"case": p.case, "status": "running", "overrides": p.overrides}))


@pytest.mark.liggghts
def test_static_tags_survive_the_restart(tmp_path, launcher_or_skip):
    """Half jammed, tag static: beads that crossed the boundary before the restart keep their level.

    Gravity along -x (200 m/s^2) carries the middle ring's beads, distal (v = 1) at the start,
    past x = L/2 before step 300: fix vacuum/contact's per-atom zones must come from the
    restart file (deciding them again there would make them proximal, v = 0). Reference: the
    uninterrupted run; tolerance: the dump's print precision (1e-5 relative + 1e-12 m), the
    levels (f_vac) exactly.
    """
    ov = dict(SLEEVE, gravity=[-200.0, -9.81, 0.0])
    p = cases.load_case("3d_half_jammed", ov)
    assert p.vacuum_tag == "static" and p.vacuum_profile == "half"
    full = runner.run_case(p, run_dir=tmp_path / "full", quiet=True, plot=False, analyze=False)
    assert full["status"] == "ok"
    _stand_in_for_a_kill(p, tmp_path / "part", 350)
    info = runner.run_case(p, run_dir=tmp_path / "part", quiet=True, plot=False, analyze=False, resume=True)
    assert info["status"] == "ok" and info["resumed_from"] == [300]
    a, b = dump.read_dump(tmp_path / "full" / "dump.atoms"), dump.read_dump(tmp_path / "part" / "dump.atoms")
    at300 = a.frame(list(a.steps).index(300))
    crossed = at300[(at300.type == 2) & (at300.x < p.vacuum_boundary_x) & (at300.f_vac == 1.0)]
    assert len(crossed) >= 3  # the premise: tags decided again at step 300 would differ
    assert list(a.steps) == list(b.steps)
    for k in range(a.n_frames):
        fa, fb = a.frame(k), b.frame(k)
        assert np.array_equal(fa.f_vac.to_numpy(), fb.f_vac.to_numpy())
        xa, xb = fa[["x", "y", "z"]].to_numpy(), fb[["x", "y", "z"]].to_numpy()
        assert np.all(np.abs(xa - xb) <= 1e-5 * np.abs(xa) + 1e-12)


@pytest.mark.liggghts
def test_membrane_chambers_and_work_survive_the_restart(tmp_path, launcher_or_skip):
    """Membrane half jammed: chambers (septum), static zones, sections spin, history contacts, time ramps.

    Resumed at step 1000 of 2000 while the vacuum and the tip load ramp in time: the dump, and
    the thermo columns (tip, energies, fix vacuum/membrane's accumulated pressure work `mem`),
    equal the uninterrupted run's to print precision (1e-5 relative + 1e-12 in the dump; the
    log's 8 digits: 1e-6 relative + 1e-14).
    """
    ov = {"n_core": 9, "sleeve_rings": 8, "duration": 0.05, "dump_interval": 0.0025, "restart_interval": 0.0125,
          "thermo_count": 100, "vacuum_ramp_time": 0.01, "tip_force_start": 0.01, "tip_force_ramp": 0.02}
    p = cases.load_case("3d_membrane_half_jammed", ov)
    assert p.membrane_chambers and p.core_nodes == "sections" and p.contact_tangential == "history"
    full = runner.run_case(p, run_dir=tmp_path / "full", quiet=True, plot=False, analyze=False)
    assert full["status"] == "ok", full["message"]
    _stand_in_for_a_kill(p, tmp_path / "part", 1100)
    info = runner.run_case(p, run_dir=tmp_path / "part", quiet=True, plot=False, analyze=False, resume=True)
    assert info["status"] == "ok" and info["resumed_from"] == [1000], info["message"]
    ta, tb = log.thermo(tmp_path / "full" / "log.liggghts"), log.thermo(tmp_path / "part" / "log.liggghts")
    assert list(ta["Step"]) == list(tb["Step"])
    work = log.column(ta, "f_mem").to_numpy()
    assert abs(work[-1]) > 1e3 * abs(work[len(work) // 2] - work[len(work) // 2 - 1]) > 0  # it accumulates
    va, vb = ta.to_numpy(dtype=float), tb.to_numpy(dtype=float)
    assert np.all(np.abs(va - vb) <= 1e-6 * np.abs(va) + 1e-14)
    xa = dump.read_dump(tmp_path / "full" / "dump.atoms").positions
    xb = dump.read_dump(tmp_path / "part" / "dump.atoms").positions
    assert np.all(np.abs(xa - xb) <= 1e-5 * np.abs(xa) + 1e-12)


def test_thermo_reads_an_appended_log_as_one_run(tmp_path):
    """A table starting at step S replaces the earlier rows from S on (the interrupted part's tail)."""
    text = ("Step Time v_tip_y\n0 0 0.0\n100 0.1 -1.0\n200 0.2 -2.0\n300 0.3 -3.0\n"
            "Step Time v_tip_y\n200 0.2 -2.0\n300 0.3 -3.5\nLoop time of 1.0 on 1 procs\n")
    (tmp_path / "log.liggghts").write_text(text)
    t = log.thermo(tmp_path / "log.liggghts")
    assert list(t["Step"]) == [0, 100, 200, 300] and float(t["v_tip_y"].iloc[-1]) == -3.5
    text = ("Step Time v_tip_y\n0 0 0.0\n100 0.1 -1.0\n200 0.2 -2.0\n300 0.3 -3.0\n"
            "Step Time v_tip_y\n100 0.1 -1.0\n")  # resumed at 100, killed again: 200, 300 are not this run's
    (tmp_path / "log.liggghts").write_text(text)
    assert list(log.thermo(tmp_path / "log.liggghts")["Step"]) == [0, 100]


def test_restart_interval_is_a_case_key():
    p = cases.load_case("core_only", {"restart_interval": 0.5})
    assert p.restart_every == round(0.5 / p.dt)
    assert cases.load_case("core_only", {"restart_interval": 0.0}).restart_every == 0
    text = render.render_case(cases.load_case("core_only", {"restart_interval": 0.0}))
    assert "\nrestart " not in text and "restart/verlet\n" in text  # no restart command, the fix without 'every'
    assert "restart ${restart_every} restart.*" in render.render_case(p)
    with pytest.raises(UserError, match="restart_interval"):
        cases.load_case("core_only", {"restart_interval": -1.0})
