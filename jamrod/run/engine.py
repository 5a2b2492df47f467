"""Running LIGGGHTS decks through the project's launcher, build/liggghts-jamrod.

One place that knows where the launcher is and how to call it (serial or
under mpirun), used by `jamrod run`, the sweeps, the tests and the benchmarks.

Every launch gets its own Open MPI session directory (``mpi_session_dir``), and a launch that
dies before LIGGGHTS started (``launch_failed``: Open MPI's start-up, not the deck) is tried once
more by ``run_liggghts``; ``jamrod.run.runner`` does the same for ``start_liggghts``.
"""
from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import tempfile
import time
import weakref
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


def launch_environment(np: int = 1, session_dir: Path | str | None = None) -> dict:
    """The environment of a LIGGGHTS process: Open MPI settings that cut its start-up and share cores.

    ``session_dir``: the Open MPI session directory base of this launch alone (``mpi_session_dir``).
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
    if session_dir is not None:
        # Open MPI 4 (ORTE: Debian bookworm's 4.1) keeps a session directory <base>/ompi.<host>.<uid>/jf.<job
        # family>/; every isolated singleton has job family 0, so concurrent one-rank runs share jf.0 and
        # one's clean-up at MPI_Finalize removes it while another creates it ("A call to mkdir was unable to
        # create the desired directory", then "Local abort before MPI_INIT completed"). A base of its own
        # per launch shares nothing. orte_tmpdir_base is ORTE's name (Open MPI 5's PRRTE ignores it).
        env.setdefault("OMPI_MCA_orte_tmpdir_base", str(session_dir))
    return env


def mpi_session_dir() -> Path:
    """A new, empty folder for one launch's Open MPI session directory (in the system's temp folder:
    short paths, since Open MPI puts sockets there); remove it with ``remove_session_dir``."""
    return Path(tempfile.mkdtemp(prefix="jamrod-mpi-"))


def remove_session_dir(path: Path | str) -> None:
    shutil.rmtree(path, ignore_errors=True)


# What Open MPI prints when a process dies in MPI_Init: help blocks, each between two dashed lines
# (orte/util/show_help.c), then "*** An error occurred in MPI_Init ..." lines (ompi/runtime/ompi_mpi_init.c).
_DASHES = re.compile(r"^\s*-{20,}\s*$")
# Signals that stop a run from outside (Ctrl-C, kill, a scheduler, a closed terminal): never a launch failure.
_OUTSIDE_STOPS = (signal.SIGINT, signal.SIGKILL, signal.SIGTERM, signal.SIGHUP)


def launch_failed(returncode: int | None, output: str, started: bool) -> bool:
    """True for a launch that died before LIGGGHTS started: a non-zero exit, not by a signal that stops
    runs from outside, nothing written to the log or dump (``started`` False) and no LIGGGHTS ERROR line."""
    if not returncode or started or -returncode in _OUTSIDE_STOPS:
        return False
    return not any(line.startswith("ERROR") for line in (output or "").splitlines())


def launch_message(output: str, returncode: int | None) -> str:
    """One line naming why a launch failed: Open MPI's first help block (its sentence and details),
    else its '***' lines, else the output's last lines."""
    lines = (output or "").splitlines()
    blocks, current, inside = [], [], False
    for line in lines:
        if _DASHES.match(line):
            if inside:
                blocks.append(current)
            current, inside = [], not inside
        elif inside:
            current.append(line.strip())
    blocks = [b for b in blocks if any(b)]
    if blocks:
        text = re.sub(r"\s+", " ", " ".join(blocks[0])).strip()
        text = re.split(r" Please check| There are many reasons", text)[0]  # Open MPI's generic advice
        return f"Open MPI could not start: {text}"[:400]
    stars = [ln.strip("* ").strip() for ln in lines if ln.startswith("***")]
    if stars:
        return f"Open MPI could not start: {'; '.join(stars)}"[:400]
    tail = [ln.strip() for ln in lines if ln.strip()][-3:]
    return " | ".join(tail) if tail else f"exit code {returncode} before LIGGGHTS started (no output)"


def files_state(cwd: Path | str, names) -> tuple:
    """Sizes of a run's output files (None when absent): unchanged after a launch = it never started."""
    out = []
    for name in names:
        path = Path(cwd) / name
        out.append(path.stat().st_size if path.is_file() else None)
    return tuple(out)


def run_liggghts(deck: Path | str, cwd: Path | str, np: int = 1, variables: dict | None = None,
                 log: str = "log.liggghts", timeout: float | None = None,
                 stdout=None) -> subprocess.CompletedProcess:
    """Run a deck in `cwd`; returns the CompletedProcess (stdout/stderr captured unless `stdout` given).

    The deck path is taken relative to `cwd` if relative. LIGGGHTS errors give a
    non-zero return code; the message is the last 'ERROR' line of the log or stdout. A launch that
    dies before LIGGGHTS starts (``launch_failed``) is tried once more; the CompletedProcess then
    has ``launch_retry`` (the first attempt's ``launch_message``).
    """
    cmd = liggghts_command(deck, np=np, variables=variables, log=log, screen=stdout is not None)
    watched = [name for name in (log, "dump.atoms") if name]
    retry = None
    for attempt in (1, 2):
        before = files_state(cwd, watched)
        session = mpi_session_dir()
        try:
            env = launch_environment(np, session)
            if stdout is not None:
                proc = subprocess.run(cmd, cwd=cwd, env=env, stdout=stdout, stderr=subprocess.STDOUT,
                                      text=True, timeout=timeout)
            else:
                proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
        finally:
            remove_session_dir(session)
        output = (proc.stdout or "") + (proc.stderr or "")
        started = files_state(cwd, watched) != before
        if attempt == 2 or not launch_failed(proc.returncode, output, started):
            break
        retry = launch_message(output, proc.returncode)
    proc.launch_retry = retry
    return proc


def start_liggghts(deck: Path | str, cwd: Path | str, output: Path | str, np: int = 1,
                   variables: dict | None = None, log: str | None = "log.liggghts") -> subprocess.Popen:
    """Start a deck in `cwd` without waiting; LIGGGHTS' stdout and stderr go to the file `output`.

    The process stays in the caller's process group (a Ctrl-C or a kill of the group reaches
    it) and gets SIGTERM when the calling process dies (Linux), so no run outlives its jamrod.
    Its Open MPI session directory is its own (``mpi_session_dir``), removed when the Popen object is.
    """
    cmd = liggghts_command(deck, np=np, variables=variables, log=log, screen=False)
    session = mpi_session_dir()
    env = launch_environment(np, session)
    try:
        with open(output, "w") as out:
            proc = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=out, stderr=subprocess.STDOUT, text=True,
                                    preexec_fn=_die_with_parent)
    except BaseException:
        remove_session_dir(session)
        raise
    weakref.finalize(proc, remove_session_dir, session)
    return proc


def stop_run(proc: subprocess.Popen, signalled: bool, grace: float = 15.0) -> None:
    """Stop a started run and everything it started, and return only once all of it has ended.

    ``signalled``: a Ctrl-C at the terminal already reached the process (its whole foreground group),
    so it gets time to end before SIGTERM: mpirun, given a second signal while it stops its ranks,
    exits at once and leaves them running (Open MPI's "forcibly terminate"), and they would go on
    writing the dump and the log after the run was read as stopped. mpirun's ranks are in process
    groups of their own: they are waited for (and SIGTERM, then SIGKILL, after ``grace``) by their pids.
    """
    ranks = _descendants(proc.pid)
    if proc.poll() is None and not (signalled and _wait_exit(proc, min(5.0, grace))):
        proc.terminate()
    if not _wait_exit(proc, grace):
        proc.kill()
        proc.wait()
    for sig in (None, signal.SIGTERM, signal.SIGKILL):
        alive = [pid for pid in ranks if _alive(pid)]
        if not alive:
            return
        for pid in alive if sig is not None else ():
            try:
                os.kill(pid, sig)
            except ProcessLookupError:
                pass
        deadline = time.time() + grace
        while time.time() < deadline and any(_alive(pid) for pid in alive):
            time.sleep(0.05)


def _wait_exit(proc: subprocess.Popen, timeout: float) -> bool:
    try:
        proc.wait(timeout)
        return True
    except subprocess.TimeoutExpired:
        return False


def _descendants(pid: int) -> list[int]:
    """Pids of every process below `pid` (Linux /proc; none elsewhere)."""
    parents = {}
    for entry in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = entry.read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue
        parents.setdefault(int(fields[1]), []).append(int(entry.parent.name))
    out, todo = [], [pid]
    while todo:
        kids = parents.get(todo.pop(), [])
        out += kids
        todo += kids
    return out


def _alive(pid: int) -> bool:
    """The process exists and is not a zombie (an orphan's zombie is reaped by init)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state != "Z"


def _die_with_parent() -> None:
    """In the child before exec: SIGTERM when the parent dies; Ctrl-C stops it even where the parent ignores it."""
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
