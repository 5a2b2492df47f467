"""Benchmark: how often a one-rank launch fails to start when several start at once.

    .venv/bin/python bench/bench_launch.py [--streams 3] [--launches 300] [--shared]

`streams` threads each start `launches / streams` runs of a trivial deck (a box, `run 0`, a print)
back to back, as a sweep with -j 3 does, and count the launches lost (non-zero exit or no print in
the log) and the launches that needed the engine's one retry (engine.run_liggghts' launch_retry).

--shared launches as jamrod did before each launch had its own Open MPI session directory: the
isolated singletons then share <tmp>/ompi.<host>.<uid>/jf.0 and, without the retry, a launch is
lost whenever another's clean-up removes that folder while it creates it (measured on this 2-core
machine: 1 of 300 and 6 of 900 lost, "A call to mkdir was unable to create the desired directory").
Prints the counts and the messages of the first failures.
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

DECK = ("units si\natom_style sphere\nregion box block -1 1 -1 1 -1 1 units box\ncreate_box 1 box\n"
        "atom_modify sort 0 0.0\nrun 0\nprint launch-ok\n")


def launch(folder: Path, shared: bool) -> tuple[bool, str | None, str]:
    """(started and finished, the retry's message or None, output) of one launch of DECK in `folder`."""
    from jamrod.run import engine

    (folder / "in.deck").write_text(DECK)
    if shared:
        cmd = engine.liggghts_command("in.deck", np=1)
        proc = subprocess.run(cmd, cwd=folder, env=engine.launch_environment(1), capture_output=True, text=True,
                              timeout=300)
        retry = None
    else:
        proc = engine.run_liggghts("in.deck", folder, timeout=300)
        retry = proc.launch_retry
    log = folder / "log.liggghts"
    ok = proc.returncode == 0 and log.is_file() and "launch-ok" in log.read_text(errors="replace")
    return ok, retry, (proc.stdout or "") + (proc.stderr or "")


def streams(n_streams: int, launches: int, shared: bool = False) -> dict:
    """{"launches", "lost", "retried", "messages"} of `launches` launches on `n_streams` threads."""
    from jamrod.run import engine

    done, lost, retried, messages = [], [], [], []
    lock = threading.Lock()
    per = [launches // n_streams + (k < launches % n_streams) for k in range(n_streams)]

    def stream(k: int, root: Path) -> None:
        for i in range(per[k]):
            folder = root / f"s{k}_{i}"
            folder.mkdir()
            try:
                ok, retry, output = launch(folder, shared)
            except OSError as exc:  # the launcher itself unusable (rebuilt meanwhile): lost, and said why
                ok, retry, output = False, None, f"{type(exc).__name__}: {exc}"
            with lock:
                done.append(folder.name)
                if not ok:
                    lost.append(folder.name)
                    messages.append(engine.launch_message(output, None))
                if retry:
                    retried.append(folder.name)
                    messages.append(retry)

    with tempfile.TemporaryDirectory(prefix="bench_launch_") as tmp:
        threads = [threading.Thread(target=stream, args=(k, Path(tmp))) for k in range(n_streams)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    return {"launches": len(done), "lost": len(lost), "retried": len(retried), "messages": messages}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--streams", type=int, default=3)
    ap.add_argument("--launches", type=int, default=300)
    ap.add_argument("--shared", action="store_true", help="one shared session directory, no retry (the old way)")
    args = ap.parse_args(argv)
    t0 = time.time()
    out = streams(args.streams, args.launches, args.shared)
    mode = "shared session directory, no retry" if args.shared else "a session directory per launch, one retry"
    print(f"{out['launches']} one-rank launches in {args.streams} concurrent streams ({mode}): "
          f"{out['lost']} lost, {out['retried']} retried, {time.time() - t0:.0f} s")
    for msg in out["messages"][:5]:
        print(f"  {msg}")
    return 1 if out["lost"] else 0


if __name__ == "__main__":
    sys.exit(main())
