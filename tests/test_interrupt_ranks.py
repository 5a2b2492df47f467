"""Ctrl-C on a two-rank run: every rank stops before the run is read, and the resume hint keeps --np.

mpirun puts its ranks in process groups of their own, so a terminal's Ctrl-C reaches jamrod and
mpirun only; mpirun then stops its ranks, and a second signal while it does so makes it exit at once
and leave them running (they went on writing the dump and the log after jamrod had reported the
step). Reference: the run folder itself once everything has ended: the step jamrod reports is the
last step of the log and of the dump, and neither grows afterwards (no rank left over).
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from jamrod.run import resume
from postproc import log

pytestmark = [pytest.mark.liggghts, pytest.mark.mpi]

# the bare core, 200000 steps (~8 s on two ranks here): long enough to be stopped mid-run
LONG = {"duration": 40.0, "dt": 2.0e-4, "dump_interval": 0.02, "restart_interval": 0.4, "thermo_count": 1000}


def test_ctrl_c_on_two_ranks_reports_the_last_step_and_keeps_np(tmp_path):
    run_dir = tmp_path / "r"
    sets = [arg for k, v in LONG.items() for arg in ("--set", f"{k}={v!r}")]
    # as from a terminal: jamrod in a foreground group of its own with SIGINT at its default
    proc = subprocess.Popen([sys.executable, "-m", "jamrod", "run", "core_only", *sets, "--np", "2", "-o", str(run_dir)],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    t0 = time.time()
    while time.time() - t0 < 120:
        table = log.thermo(run_dir / "log.liggghts")
        if len(table) and int(table["Step"].max()) >= 4000:
            break
        if proc.poll() is not None:
            pytest.fail(f"the run ended before it could be interrupted:\n{proc.stdout.read()}")
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGINT)  # the terminal's Ctrl-C: jamrod's whole foreground group
    out, _ = proc.communicate(timeout=120)
    info = json.loads((run_dir / "run.json").read_text())
    sizes = [(run_dir / name).stat().st_size for name in ("log.liggghts", "dump.atoms")]
    time.sleep(2.0)  # a rank left running would write a frame every 100 steps (~5 ms) and a row every 200
    assert [(run_dir / name).stat().st_size for name in ("log.liggghts", "dump.atoms")] == sizes, out
    last_row = int(log.thermo(run_dir / "log.liggghts")["Step"].max())
    last_frame = resume.frame_offsets(run_dir / "dump.atoms")[-1][0]
    assert info["status"] == "interrupted", out
    assert info["step_reached"] == max(last_row, last_frame) < 200000
    assert f"stopped at step {info['step_reached']} of 200000" in info["message"]
    assert f"jamrod run core_only --np 2 --resume {run_dir}" in info["message"]
