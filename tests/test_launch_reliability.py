"""Launches that start when others do: none is lost, and a launch that dies in MPI_Init is tried again.

Isolated Open MPI singletons (one-rank runs without mpirun) all have job family 0, so with one
shared session folder (<tmp>/ompi.<host>.<uid>/jf.0) one run's clean-up removes the folder another
is creating (bench/bench_launch.py --shared: 8 of 2100 launches lost in three streams on this 2-core
machine). Each launch now has its own session folder (jamrod.run.engine.mpi_session_dir), and a
launch that dies before LIGGGHTS starts is run once more (engine.launch_failed).

References: Open MPI's own session folder, seen inside the launch's folder while it runs (the
variable is honoured); counts of launches, exact; the failing launcher's message, verbatim.
The 300 launches take 10-30 s here (bench/bench_launch.py runs any number).
"""
from __future__ import annotations

import gc
import importlib.util
import json
import stat
import time
from pathlib import Path

import pytest

from jamrod.run import engine, runner, sweeps

pytestmark = pytest.mark.liggghts

ROOT = Path(__file__).resolve().parents[1]

# What Open MPI 4.1 printed for a lost launch (bench/bench_launch.py --shared), shortened to its blocks.
MPI_INIT_FAILURE = """\
--------------------------------------------------------------------------
A call to mkdir was unable to create the desired directory:

  Directory: /tmp/ompi.vm.0/jf.0
  Error:     No such file or directory

Please check to ensure you have adequate permissions to perform
the desired operation.
--------------------------------------------------------------------------
[vm:14632] [[0,1],0] ORTE_ERROR_LOG: Error in file ../../../orte/util/session_dir.c at line 107
--------------------------------------------------------------------------
It looks like orte_init failed for some reason; your parallel process is
likely to abort.
--------------------------------------------------------------------------
*** An error occurred in MPI_Init
*** on a NULL communicator
*** MPI_ERRORS_ARE_FATAL (processes in this communicator will now abort,
***    and potentially your MPI job)
[vm:14632] Local abort before MPI_INIT completed completed successfully, but am not able to aggregate error messages
"""
MKDIR_MESSAGE = ("Open MPI could not start: A call to mkdir was unable to create the desired directory: "
                 "Directory: /tmp/ompi.vm.0/jf.0 Error: No such file or directory")


def bench_launch():
    spec = importlib.util.spec_from_file_location("bench_launch", ROOT / "bench" / "bench_launch.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_launch_message_is_open_mpis_first_block():
    assert engine.launch_message(MPI_INIT_FAILURE, 1) == MKDIR_MESSAGE
    stars = "\n".join(line for line in MPI_INIT_FAILURE.splitlines() if line.startswith("***"))
    assert engine.launch_message(stars, 1) == ("Open MPI could not start: An error occurred in MPI_Init; "
                                               "on a NULL communicator; MPI_ERRORS_ARE_FATAL (processes in this "
                                               "communicator will now abort,; and potentially your MPI job)")


def test_only_a_launch_that_never_started_counts_as_a_launch_failure():
    assert engine.launch_failed(1, MPI_INIT_FAILURE, started=False)
    assert not engine.launch_failed(0, "", started=False)                      # it ran
    assert not engine.launch_failed(1, MPI_INIT_FAILURE, started=True)         # it wrote its log: the deck failed
    assert not engine.launch_failed(1, "ERROR: Cannot open file bag.data", started=False)  # LIGGGHTS' own error
    assert not engine.launch_failed(-2, "", started=False)                     # Ctrl-C
    assert not engine.launch_failed(-15, "", started=False)                    # SIGTERM


def test_each_launch_has_an_open_mpi_session_folder_of_its_own(tmp_path, monkeypatch):
    """Two one-rank runs at once: each one's Open MPI session folder is inside its own launch folder
    (so Open MPI honours OMPI_MCA_orte_tmpdir_base), the two differ, and both are gone afterwards."""
    made = []
    original = engine.mpi_session_dir

    def recording():
        made.append(original())
        return made[-1]

    monkeypatch.setattr(engine, "mpi_session_dir", recording)
    procs = []
    for k in range(2):
        folder = tmp_path / f"run{k}"
        folder.mkdir()
        (folder / "in.deck").write_text("units si\nshell sleep 3\nprint done\n")
        procs.append(engine.start_liggghts("in.deck", folder, folder / "out.txt"))
    deadline = time.time() + 60
    while time.time() < deadline and not all(list(d.glob("ompi.*")) for d in made):
        time.sleep(0.05)
    inside = [sorted(p.relative_to(d).as_posix() for p in d.glob("ompi.*/*")) for d in made]
    for proc in procs:
        assert proc.wait(60) == 0
    assert len(made) == 2 and made[0] != made[1]
    assert all(entries for entries in inside), inside  # Open MPI wrote its session folder there
    del procs, proc
    gc.collect()
    assert not any(d.exists() for d in made)


def test_300_one_rank_launches_in_three_streams_none_lost():
    out = bench_launch().streams(3, 300)
    assert out["launches"] == 300
    assert (out["lost"], out["retried"]) == (0, 0), out["messages"]


def failing_first_launcher(tmp_path: Path, real: Path, always: bool = False) -> str:
    """A launcher whose first call (or every call) dies as Open MPI's MPI_Init does; the others run `real`.
    mkdir is atomic: of concurrent first calls exactly one fails."""
    (tmp_path / "mpi_failure.txt").write_text(MPI_INIT_FAILURE)
    script = tmp_path / "flaky-launcher"
    test = "true" if always else f'mkdir "{tmp_path}/failed-once" 2>/dev/null'
    script.write_text("#!/bin/sh\n"
                      f'if {test}; then cat "{tmp_path}/mpi_failure.txt" >&2; exit 1; fi\n'
                      f'exec "{real}" "$@"\n')
    script.chmod(script.stat().st_mode | stat.S_IXUSR)
    return str(script)


def test_a_sweep_whose_launcher_fails_once_at_start_completes(tmp_path, monkeypatch, launcher):
    monkeypatch.setenv("JAMROD_LAUNCHER", failing_first_launcher(tmp_path, launcher))
    sweep_file = tmp_path / "two_points.toml"
    sweep_file.write_text('sweep = "core.density"\nbase = "core_only"\nvalues = [900.0, 1000.0]\n')
    csv_path = sweeps.run_sweep(sweep_file, jobs=2, out_root=tmp_path / "out", variables={"steps": 100},
                                analyze=False, plot=False, quiet=True)
    statuses = [line.split(",")[4] for line in csv_path.read_text().splitlines()[1:]]
    assert statuses == ["ok", "ok"]
    infos = [json.loads(p.read_text()) for p in sorted((tmp_path / "out").glob("*/run.json"))]
    retried = [info for info in infos if info.get("launch_retry")]
    assert len(retried) == 1 and retried[0]["launch_retry"] == MKDIR_MESSAGE


def test_a_launch_that_never_starts_is_a_failed_run_naming_the_mpi_message(tmp_path, monkeypatch, launcher):
    monkeypatch.setenv("JAMROD_LAUNCHER", failing_first_launcher(tmp_path, launcher, always=True))
    info = runner.run_case("core_only", run_dir=tmp_path / "run", variables={"steps": 100}, quiet=True,
                           analyze=False, plot=False)
    assert info["status"] == "failed"
    assert info["message"] == f"LIGGGHTS did not start, twice: {MKDIR_MESSAGE}"
    assert info["launch_retry"] == MKDIR_MESSAGE
