"""Sweeps that survive a kill, and sweeps run off the machine (jamrod/run/sweeps.py: resume, emit, collect).

The sweep: the core alone (no neighbour list: a resumed run repeats the uninterrupted one's
sums in the same order, fix restart/verlet carrying Verlet's state) over two tip loads, each
with its k_eff twin: four runs of 20000 steps. Reference: the same sweep run uninterrupted on
this machine; every table is compared byte for byte (its numbers are printed to 10 digits).
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from jamrod.run import engine, resume, sweeps
from postproc.errors import UserError

SWEEP = 'sweep = "tip_force_start"\nbase = "core_only"\nvalues = [0.0, 0.5]\nkeff = true\n'
SET = {"duration": 4.0, "dump_interval": 0.02, "restart_interval": 0.4, "thermo_count": 200}
POINTS = ["tip_force_start-0", "tip_force_start-0_dF", "tip_force_start-0.5", "tip_force_start-0.5_dF"]


@pytest.fixture(scope="module")
def launcher_or_skip(launcher):
    # the name is kept for the tests that ask for it: a launcher that is not built fails them (conftest's
    # fixture), it never skips them
    return launcher


@pytest.fixture(scope="module")
def reference(tmp_path_factory, launcher_or_skip):
    """The sweep file and the table of the uninterrupted sweep."""
    root = tmp_path_factory.mktemp("sweep")
    sweep_file = root / "load_sweep.toml"
    sweep_file.write_text(SWEEP)
    csv_path = sweeps.run_sweep(sweep_file, jobs=2, overrides=SET, out_root=root / "full", quiet=True, plot=False)
    return sweep_file, csv_path.read_text()


def _set_args() -> list[str]:
    out = []
    for k, v in SET.items():
        out += ["--set", f"{k}={v!r}"]
    return out


def _snapshot(folder: Path) -> dict:
    return {p.name: (p.stat().st_mtime_ns, p.read_bytes()) for p in sorted(folder.iterdir()) if p.is_file()}


@pytest.mark.liggghts
def test_killed_sweep_resumes_to_the_same_table(tmp_path, reference):
    """SIGKILL of the whole sweep (jamrod, workers, LIGGGHTS) mid-way; --resume: identical table, ok folders untouched."""
    sweep_file, table = reference
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "jamrod", "sweep", str(sweep_file), "-j", "2", *_set_args(), "-o", str(out)]
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
    t0 = time.time()
    try:  # kill once the first pair is done and the second pair is under way
        while time.time() - t0 < 120:
            done = [n for n in POINTS if (out / n / "summary.json").is_file()]
            going = [n for n in POINTS if n not in done
                     and 7000 <= resume.last_step_seen(out / n, "log.liggghts") < 16000]
            if done and going:
                break
            if proc.poll() is not None:
                pytest.fail("the sweep ended before it could be killed")
            time.sleep(0.02)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    assert not (out / "sweep.csv").exists()
    before = {n: _snapshot(out / n) for n in done}
    assert subprocess.run([*cmd, "--resume"], capture_output=True, text=True).returncode == 0
    assert (out / "sweep.csv").read_text() == table
    for n in done:
        assert _snapshot(out / n) == before[n], f"{n} finished before the kill and was touched"
    resumed = [n for n in going if json.loads((out / n / "run.json").read_text())["resumed_from"]]
    assert resumed, "no interrupted point continued from its restart file"


@pytest.mark.liggghts
def test_emit_commands_xargs_then_collect(tmp_path, reference):
    """--emit commands, the lines run by `xargs -P 2`, --collect: the local sweep's table."""
    sweep_file, table = reference
    out = tmp_path / "emitted"
    jamrod = [sys.executable, "-m", "jamrod", "sweep", str(sweep_file), *_set_args()]
    subprocess.run([*jamrod, "--emit", "commands", str(out)], check=True, capture_output=True)
    lines = (out / "commands.txt").read_text().splitlines()
    assert len(lines) == len(POINTS) and all("--resume" in ln for ln in lines)
    partial = subprocess.run([*jamrod, "--collect", str(out)], capture_output=True, text=True)
    assert partial.returncode == 1 and "4 run(s) not finished ok" in partial.stdout and "(pending)" in partial.stdout
    subprocess.run(f"xargs -P 2 -d '\\n' -n 1 sh -c < {out / 'commands.txt'}", shell=True, check=True,
                   capture_output=True)
    done = subprocess.run([*jamrod, "--collect", str(out)], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
    assert (out / "sweep.csv").read_text() == table


@pytest.mark.liggghts
def test_emit_slurm_script(tmp_path, reference):
    """The job-array script passes `bash -n` and maps each array index to exactly one point."""
    sweep_file, _ = reference
    out = tmp_path / "slurm"
    path = sweeps.emit(sweep_file, "slurm", out, np=2, overrides=SET)
    text = path.read_text()
    assert subprocess.run(["bash", "-n", str(path)], capture_output=True).returncode == 0
    assert f"#SBATCH --array=0-{len(POINTS) - 1}" in text and "#SBATCH --ntasks=2" in text
    arms = [ln.strip() for ln in text.splitlines() if ln.strip()[:2].rstrip(")").isdigit()]
    assert [a.split(")")[0] for a in arms] == [str(i) for i in range(len(POINTS))]
    named = [a.rsplit("# point ", 1)[1] for a in arms]
    assert sorted(named) == sorted(POINTS)
    for arm, name in zip(arms, named):
        assert f"--resume {out.resolve() / name}" in arm and "--np 2" in arm
        assert (out / name / "in.deck").is_file()


@pytest.mark.liggghts
def test_collect_and_resume_errors(tmp_path, reference):
    """--collect of an incomplete folder reports what is missing (not fatal); folders of another sweep are refused."""
    sweep_file, _ = reference
    out = tmp_path / "e"
    sweeps.emit(sweep_file, "commands", out, overrides=SET)
    import shutil

    shutil.rmtree(out / POINTS[1])
    csv_path, not_done = sweeps.collect(sweep_file, out, overrides=SET, plot=False)
    assert csv_path.is_file() and dict(not_done)[POINTS[1]] == "missing" and len(not_done) == 4
    with pytest.raises(UserError, match="holds another sweep"):
        sweeps.collect(sweep_file, out, overrides=dict(SET, duration=2.0), plot=False)
    with pytest.raises(UserError, match="not a sweep folder"):
        sweeps.run_sweep(sweep_file, overrides=SET, out_root=tmp_path, resume=True, quiet=True)
    with pytest.raises(UserError, match="not empty"):
        sweeps.emit(sweep_file, "commands", out, overrides=SET)
