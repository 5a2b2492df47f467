"""Running LIGGGHTS decks through the project's launcher, build/liggghts-jamrod.

One place that knows where the launcher is and how to call it (serial or
under mpirun), used by `jamrod run`, the sweeps, the tests and the benchmarks.
"""
from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

from jamcommon.errors import UserError

from ..paths import LAUNCHER, REPO_ROOT


def find_launcher() -> Path:
    """Path of build/liggghts-jamrod ($JAMROD_LAUNCHER overrides); UserError if it is not built."""
    path = Path(os.environ.get("JAMROD_LAUNCHER", LAUNCHER))
    if not path.is_file():
        raise UserError(f"launcher {path} not found: run `make build` first")
    return path


def liggghts_command(deck: Path | str, np: int = 1, variables: dict | None = None,
                     log: Path | str | None = "log.liggghts", screen: bool = False) -> list[str]:
    """The command line that runs `deck` on `np` MPI ranks with `-var NAME VALUE` overrides."""
    cmd = [str(find_launcher()), "-in", str(deck)]
    for name, value in (variables or {}).items():
        cmd += ["-var", str(name), str(value)]
    cmd += ["-log", str(log) if log else "none"]
    if not screen:
        cmd += ["-screen", "none"]
    if np > 1:
        mpirun = shutil.which("mpirun")
        if mpirun is None:
            raise UserError("mpirun not found: install openmpi-bin (make setup)")
        # --oversubscribe: CI machines have 2 cores; --allow-run-as-root: CI runs as root.
        extra = ["--oversubscribe", "--allow-run-as-root"] if _is_openmpi(mpirun) else []
        cmd = [mpirun, "-np", str(np), *extra, *cmd]
    return cmd


def _is_openmpi(mpirun: str) -> bool:
    try:
        out = subprocess.run([mpirun, "--version"], capture_output=True, text=True, timeout=30).stdout
    except (OSError, subprocess.TimeoutExpired):
        return False
    return "Open MPI" in out or "OpenRTE" in out


def launch_environment(np: int = 1) -> dict:
    """The environment of a LIGGGHTS process: Open MPI settings that cut its start-up and share cores.

    Settings of your own (already in the environment) win. Other MPI libraries ignore them.
    """
    env = dict(os.environ, OMPI_MCA_rmaps_base_oversubscribe="1", OMPI_ALLOW_RUN_AS_ROOT="1",
               OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    # Open MPI's ob1 point-to-point layer (shared memory / TCP) instead of probing UCX/OFI first
    # (docs/tradeoff.md, "Start-up").
    env.setdefault("OMPI_MCA_pml", "ob1")
    if np == 1:
        # One rank started without mpirun: a singleton that does not fork a runtime daemon (orted)
        # for spawning processes LIGGGHTS never spawns; MPI_Init 0.39 -> 0.14 s on a loaded 2-core machine.
        env.setdefault("OMPI_MCA_ess_singleton_isolated", "1")
    # A rank waiting at a synchronisation yields its core: on a machine shared with other jobs a
    # spinning rank otherwise holds the core its partner needs (docs/runs.md, "Two ranks").
    env.setdefault("OMPI_MCA_mpi_yield_when_idle", "1")
    return env


def run_liggghts(deck: Path | str, cwd: Path | str, np: int = 1, variables: dict | None = None,
                 log: str = "log.liggghts", timeout: float | None = None,
                 stdout=None) -> subprocess.CompletedProcess:
    """Run a deck in `cwd`; returns the CompletedProcess (stdout/stderr captured unless `stdout` given).

    The deck path is taken relative to `cwd` if relative. LIGGGHTS errors give a
    non-zero return code; the message is the last 'ERROR' line of the log or stdout.
    """
    cmd = liggghts_command(deck, np=np, variables=variables, log=log, screen=stdout is not None)
    env = launch_environment(np)
    if stdout is not None:
        return subprocess.run(cmd, cwd=cwd, env=env, stdout=stdout, stderr=subprocess.STDOUT,
                              text=True, timeout=timeout)
    return subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)


def start_liggghts(deck: Path | str, cwd: Path | str, output: Path | str, np: int = 1,
                   variables: dict | None = None, log: str | None = "log.liggghts") -> subprocess.Popen:
    """Start a deck in `cwd` without waiting; LIGGGHTS' stdout and stderr go to the file `output`.

    The process stays in the caller's process group (a Ctrl-C or a kill of the group reaches
    it) and gets SIGTERM when the calling process dies (Linux), so no run outlives its jamrod.
    """
    cmd = liggghts_command(deck, np=np, variables=variables, log=log, screen=False)
    env = launch_environment(np)
    with open(output, "w") as out:
        return subprocess.Popen(cmd, cwd=cwd, env=env, stdout=out, stderr=subprocess.STDOUT, text=True,
                                preexec_fn=_die_with_parent)


def _die_with_parent() -> None:
    """In the child before exec: SIGTERM when the parent dies; Ctrl-C stops it even where the parent ignores it."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)
    try:
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def error_message(cwd: Path | str, proc: subprocess.CompletedProcess, log: str = "log.liggghts") -> str:
    """The LIGGGHTS 'ERROR...' line of a failed run (log first, then captured output)."""
    texts = []
    logpath = Path(cwd) / log
    if logpath.is_file():
        texts.append(logpath.read_text(errors="replace"))
    texts += [proc.stdout or "", proc.stderr or ""]
    for text in texts:
        lines = [ln for ln in text.splitlines() if ln.startswith("ERROR")]
        if lines:
            return lines[-1].strip()
    tail = ((proc.stderr or "") + (proc.stdout or "")).strip().splitlines()[-3:]
    return " | ".join(tail) if tail else f"exit code {proc.returncode}"
