"""The launcher's error output: one clean ERROR line, whatever LIGGGHTS 3.8's joke generator draws.

LIGGGHTS 3.8's Error::all/one seed rand() with time(NULL) and, when the draw rand() % 10 + 1
is 1 or 2, append a "comment from the off" or a "tip of the day" read through a pointer into a
destroyed std::string (error_special.h): garbage bytes after the error line. The launcher turns
the generator off (src/main.cpp). To test that deterministically, time() is pinned by an
LD_PRELOAD shim to seconds whose glibc draw is 1 and 2 (found here with the same libc), and the
plain Debian `liggghts` is the control: under the same shim it must show the extra output, so
the shim provably drives the generator's paths.
"""
from __future__ import annotations

import ctypes
import os
import shutil
import subprocess

import pytest

pytestmark = pytest.mark.liggghts

DECKS = {
    "liggghts_error": "units si\nfrobnicate 1\n",
    "plugin_error": ("units si\natom_style sphere\nregion box block -1 1 -1 1 -1 1 units box\ncreate_box 1 box\n"
                     "fix vac all vacuum/contact kbase 1 gain 1 level 0 colour red\n"),
}


def seconds_drawing(draw: int) -> int:
    """A time(NULL) value after which srand/rand give rand() % 10 + 1 == draw (glibc)."""
    libc = ctypes.CDLL("libc.so.6")
    for t in range(1_700_000_000, 1_700_010_000):
        libc.srand(t)
        if libc.rand() % 10 + 1 == draw:
            return t
    raise AssertionError(f"no second draws {draw}")


@pytest.fixture(scope="module")
def shims(tmp_path_factory):
    """{draw: path of a shared object whose time() returns a second with that draw}."""
    cc = shutil.which("cc") or shutil.which("gcc")
    assert cc, "a C compiler is needed (the launcher is built with one)"
    folder = tmp_path_factory.mktemp("time_shim")
    out = {}
    for draw in (1, 2):  # 1: comment from the off, 2: tip of the day
        src = folder / f"shim{draw}.c"
        src.write_text("#include <time.h>\n"
                       f"time_t time(time_t *t) {{ time_t v = {seconds_drawing(draw)}; if (t) *t = v; return v; }}\n")
        lib = folder / f"shim{draw}.so"
        subprocess.run([cc, "-shared", "-fPIC", "-o", str(lib), str(src)], check=True)
        out[draw] = lib
    return out


def run_with_shim(binary, shim, deck: str, cwd) -> bytes:
    cwd.mkdir()
    (cwd / "in.deck").write_text(deck)
    env = dict(os.environ, LD_PRELOAD=str(shim))
    proc = subprocess.run([str(binary), "-in", "in.deck", "-log", "log.liggghts", "-screen", "none"], cwd=cwd,
                          env=env, capture_output=True, timeout=60)
    assert proc.returncode != 0
    return (cwd / "log.liggghts").read_bytes()


def error_tail(log: bytes) -> bytes:
    """Everything from the first ERROR line on."""
    start = log.find(b"\nERROR")
    assert start >= 0, log[-500:]
    return log[start + 1:]


@pytest.mark.parametrize("draw", [1, 2])
@pytest.mark.parametrize("deck", sorted(DECKS))
def test_error_is_one_clean_line_on_a_joke_draw(launcher, shims, tmp_path, draw, deck):
    tail = error_tail(run_with_shim(launcher, shims[draw], DECKS[deck], tmp_path / "jamrod"))
    text = tail.decode("utf-8")  # strict: garbage bytes would raise
    assert text.count("\n") == 1 and text.endswith(")\n"), text  # the ERROR line and nothing after it
    assert "Tip of the day" not in text and "Comment from the off" not in text
    if deck == "plugin_error":
        assert "Fix vacuum/contact: unknown keyword 'colour'" in text


@pytest.mark.parametrize("draw", [1, 2])
def test_control_plain_liggghts_shows_the_joke_output_under_the_shim(shims, tmp_path, draw):
    plain = shutil.which("liggghts")
    # `make setup` installs Debian's liggghts package (its binary is the control): missing, the control fails
    assert plain is not None, "no plain liggghts binary: the control needs Debian's liggghts package (make setup)"
    tail = error_tail(run_with_shim(plain, shims[draw], DECKS["liggghts_error"], tmp_path / "plain"))
    assert tail.count(b"\n") > 1, tail  # the generator appended a second line (garbage or text)


MISSING_DATA_DECK = ("units si\natom_style sphere\natom_modify map array\nboundary f f f\n"
                     "read_data bag.data\n")


def run_screen(binary, cwd) -> str:
    """A deck that reads a missing data file, run as a user runs it: its screen on a pipe."""
    cwd.mkdir()
    (cwd / "in.deck").write_text(MISSING_DATA_DECK)
    proc = subprocess.run([str(binary), "-in", "in.deck"], cwd=cwd, capture_output=True, text=True, timeout=60)
    assert proc.returncode != 0
    return proc.stdout + proc.stderr


def test_a_missing_data_file_names_itself_on_screen(launcher, tmp_path):
    """read_data's error->one prints, then MPI_Abort ends the process without flushing stdout: the
    launcher's MPI_Abort flushes first (src/main.cpp), so LIGGGHTS' own line reaches the screen."""
    out = run_screen(launcher, tmp_path / "jamrod")
    assert "ERROR on proc 0: Cannot open file bag.data" in out, out


def test_control_plain_liggghts_loses_the_missing_file_message(tmp_path):
    plain = shutil.which("liggghts")
    # `make setup` installs Debian's liggghts package (its binary is the control): missing, the control fails
    assert plain is not None, "no plain liggghts binary: the control needs Debian's liggghts package (make setup)"
    out = run_screen(plain, tmp_path / "plain")
    assert "Cannot open file" not in out, out  # Open MPI prints its MPI_ABORT notice (or fails to)
