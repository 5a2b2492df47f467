"""jamrod run / sweep: run folders, statuses, stability refusal, archives, sweeps surviving failures."""
from __future__ import annotations

import csv
import json
import math

import pytest

from jamrod.case import cases
from jamrod.run import engine
from jamrod.run import runner
from jamrod.run import sweeps
from jamrod.cli import main as cli_main


@pytest.fixture
def launcher_or_skip(launcher):
    # `make test` builds the launcher first: a missing one fails (conftest's fixture), never skips.
    return launcher


@pytest.mark.liggghts
def test_run_case_writes_the_run_folder(tmp_path, launcher_or_skip):
    run_dir = tmp_path / "r"
    info = runner.run_case("3d_half_jammed", run_dir=run_dir, variables={"steps": 300}, plot=False, quiet=True)
    assert info["status"] == "ok", info["message"]
    for name in ("in.deck", "params.json", "log.liggghts", "dump.atoms", "run.json", "summary.json"):
        assert (run_dir / name).is_file(), name
    run = json.loads((run_dir / "run.json").read_text())
    assert {"case", "status", "n_particles", "dt", "steps", "wall_s", "returncode", "message"} <= set(run)
    assert run["n_particles"] == 147 and run["steps"] == 300 and run["returncode"] == 0
    assert math.isfinite(run["figures"]["tip_y_final"])
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "ok"


@pytest.mark.liggghts
def test_existing_results_are_archived_not_lost(tmp_path, launcher_or_skip):
    run_dir = tmp_path / "r"
    runner.run_case("core_only", run_dir=run_dir, variables={"steps": 50}, analyze=False, plot=False, quiet=True)
    (run_dir / "mine.txt").write_text("keep me")
    runner.run_case("core_only", run_dir=run_dir, variables={"steps": 50}, analyze=False, plot=False, quiet=True)
    kept = [p for p in tmp_path.iterdir() if p.name.startswith("r.")]
    assert len(kept) == 1 and (kept[0] / "mine.txt").read_text() == "keep me"
    assert (run_dir / "run.json").is_file() and not (run_dir / "mine.txt").exists()


def test_stability_refusal_writes_refused_and_does_not_run(tmp_path):
    p = cases.load_case("3d_jammed", {"dt": 2e-4})
    info = runner.run_case(p, run_dir=tmp_path / "r", quiet=True)
    assert info["status"] == "refused"
    assert "exceeds 0.5 x the critical step" in info["message"] and "--force" in info["message"]
    assert not (tmp_path / "r" / "log.liggghts").exists()
    assert json.loads((tmp_path / "r" / "summary.json").read_text())["status"] == "refused"


@pytest.mark.liggghts
def test_force_passes_jamrod_check_then_engine_refuses(tmp_path, launcher_or_skip):
    # 2e-4 s is above jamrod's limit and above fix vacuum/contact's own: with --force LIGGGHTS refuses.
    p = cases.load_case("3d_jammed", {"dt": 2e-4})
    info = runner.run_case(p, run_dir=tmp_path / "r", force=True, quiet=True, variables={"steps": 20})
    assert info["status"] == "refused" and "vacuum/contact" in info["message"]


def test_cli_broken_case_is_one_clear_line(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('base = "3d_jammed"\nfriction = "high"\n')
    (tmp_path / "3d_jammed.toml").write_text((cases.CASES_DIR / "3d_jammed.toml").read_text())
    (tmp_path / "defaults.toml").write_text((cases.CASES_DIR / "defaults.toml").read_text())
    assert cli_main(["run", str(bad), "-o", str(tmp_path / "r")]) == 1
    err = capsys.readouterr().err
    assert "bad.toml" in err and "'friction'" in err and "must be a number" in err
    assert not (tmp_path / "r").exists()


def test_cli_run_refused_exit_code(tmp_path, capsys):
    assert cli_main(["run", "2d_jammed", "--set", "dt=3e-4", "-o", str(tmp_path / "r")]) == 1
    assert "refused" in capsys.readouterr().out


def test_sweep_points_of_the_seed_sweep():
    pts = sweeps.sweep_points("3d_vacuum_sweep")
    assert len(pts) == 22
    values = sorted({pt.value for pt in pts})
    assert values == pytest.approx([0.1 * i for i in range(11)])
    twin = next(pt for pt in pts if pt.twin and pt.value == 0.5)
    assert twin.params["tip_force"][1] == pytest.approx(-0.011)
    assert twin.params["vacuum_level"] == 0.5


@pytest.mark.liggghts
def test_sweep_with_one_impossible_case_completes_the_others(tmp_path, launcher_or_skip):
    sweep_file = tmp_path / "mini_sweep.toml"
    # dt = 5e-4 s is beyond fix vacuum/contact's limit at v = 1: that point fails, the other runs.
    sweep_file.write_text('sweep = "dt"\nbase = "3d_jammed"\nvalues = [5e-5, 5e-4]\nkeff = true\n')
    csv_path = sweeps.run_sweep(sweep_file, jobs=2, out_root=tmp_path / "out", force=True,
                                variables={"steps": 200}, analyze=False, quiet=True)
    rows = list(csv.DictReader(open(csv_path)))
    assert [r["status"] for r in rows] == ["ok", "refused"]
    assert math.isfinite(float(rows[0]["tip_y_mean_last"])) and float(rows[0]["k_eff"]) > 0
    assert rows[1]["tip_y_mean_last"] == "nan"
    assert (tmp_path / "out" / "sweep.png").is_file()
    assert (tmp_path / "out" / "dt-5e-05_dF" / "run.json").is_file()


def test_k_eff_from_twin_runs():
    sw = {"key": "vacuum_level"}
    p = {"tip_force_delta": [0.0, -0.001, 0.0]}
    pts = [sweeps.SweepPoint("vacuum_level-0.5", 0.5, False, {}, p),
           sweeps.SweepPoint("vacuum_level-0.5_dF", 0.5, True, {}, p)]
    results = {"vacuum_level-0.5": {"status": "ok", "figures": {"tip_y_mean_last": -0.0200,
                                                                "bond_energy_mean_last": 1e-4}},
               "vacuum_level-0.5_dF": {"status": "ok", "figures": {"tip_y_mean_last": -0.0204}}}
    rows = sweeps.aggregate(sw, pts, results)
    assert rows[0]["k_eff"] == pytest.approx(0.001 / 0.0004)
    assert rows[0]["status"] == "ok" and rows[0]["bond_energy_total"] == 1e-4
    results["vacuum_level-0.5_dF"]["status"] = "unstable"
    rows = sweeps.aggregate(sw, pts, results)
    assert rows[0]["status"] == "unstable" and math.isnan(rows[0]["k_eff"])


@pytest.mark.liggghts
def test_vacuum_ramp_reaches_its_level(tmp_path, launcher_or_skip):
    # vacuum_ramp_time > 0: the levels rise linearly from 0 and hold at the case's value.
    # The fix's mean level (thermo f_vac[2]) at t = ramp/2 and at the end: 1e-9.
    from postproc.log import column, read_log

    run_dir = tmp_path / "ramp"
    info = runner.run_case("3d_jammed", overrides={"vacuum_ramp_time": 0.006}, run_dir=run_dir,
                           variables={"steps": 240, "thermo_every": 30}, analyze=False, plot=False, quiet=True)
    assert info["status"] == "ok", info["message"]
    table = read_log(run_dir / "log.liggghts")[-1]
    level = dict(zip(table["Time"].round(10), column(table, "f_vac[2]")))
    assert level[0.003] == pytest.approx(0.5, abs=1e-9)
    assert level[round(240 * 5e-5, 10)] == pytest.approx(1.0, abs=1e-9)


# ---------------------------------------------------------------- run status from the message prefix

def _plugin_status_prefixes() -> dict[str, str]:
    """src/run_status.h's prefixes, {status: prefix}: the plugin's own list, read independently of runner.py."""
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "src" / "run_status.h").read_text()
    found = re.findall(r'^#define JAMROD_STATUS_(\w+) "(jamrod-status: (\w+) )"$', text, re.M)
    assert found, "no JAMROD_STATUS_ prefix in src/run_status.h"
    for macro, _, status in found:
        assert macro == status.upper(), (macro, status)
    return {status: prefix for _, prefix, status in found}


def test_every_stop_status_is_read_from_its_prefix_and_only_from_it():
    # Reference: the plugin's list of prefixes (src/run_status.h) against the runner's statuses.
    # Exact string classification, no tolerance. Every status a stopped run can have has its
    # prefix, and every prefix is used by the plugin's code (a fix, or timestep_check.h's refusal).
    from pathlib import Path

    from postproc import names

    prefixes = _plugin_status_prefixes()
    # "settled" is a note of fix settle/stop, not a stop: a settled run finishes with status ok
    assert "settled" in prefixes and "settled" not in runner.STATUSES
    prefixes.pop("settled")
    # ok (a finished run) and interrupted (a signal from outside) are the two not read from a message
    assert set(prefixes) == set(runner.STOP_STATUSES) == set(runner.STATUSES) - {"ok", "interrupted"}
    assert all(prefix.startswith(names.STATUS_PREFIX + " ") for prefix in prefixes.values())
    src = Path(__file__).resolve().parents[1] / "src"
    code = "".join(p.read_text() for p in sorted(src.glob("*.[ch]*")) if p.name != "run_status.h")
    for status, prefix in prefixes.items():
        assert f"JAMROD_STATUS_{status.upper()} " in code, f"no code emits the {status} prefix"
        for line in (f"ERROR: {prefix}Fix x/y: some text (fix_x.cpp:12)",
                     f"ERROR on proc 1: {prefix}Fix x/y: some text (fix_x.cpp:12)"):
            assert runner._classify(1, line, {}, {}) == status, line
    # The prefix only: each status's wording without the prefix is "failed", as is a prefix
    # that is not at the start of the message or names no status.
    for line in ("ERROR: Fix guard/blowup: run blew up at step 3: atom ID 1 has a non-finite x (x)",
                 "ERROR: Fix vacuum/contact: time step 0.1 s exceeds 0.5 x the critical step 0.01 s",
                 "ERROR: Lost atoms: original 147 current 140",
                 "ERROR: Fix x/y: see jamrod-status: unstable in the manual",
                 "ERROR: jamrod-status: ok Fix x/y: some text",
                 "exit code 1"):
        assert runner._classify(1, line, {}, {}) == "failed", line


@pytest.mark.liggghts
def test_each_stop_status_is_reached_by_a_fix_through_the_launcher(run_deck):
    # One tiny deck per stop status, the real fixes' error lines classified (exact, no tolerance):
    # fix guard/blowup on a non-finite state (1e308 x 10 overflows), fix vacuum/contact above its
    # critical step (dt 1e-2 s against ~1e-4 s for k = 1000 N/m on 50 mg beads), fix chain/kelvinvoigt
    # losing an atom (it flies out of the box; `thermo_modify lost ignore` lets LIGGGHTS drop it).
    from deckkit import atom, atoms, header, materials

    bead = "set group all diameter 0.008 density 1500\n"
    decks = {
        # shrink-wrapped (the bead stays in the box), no pair style (no neighbour bins to trip over first)
        "unstable": ("units si\ndimension 3\natom_style sphere\natom_modify map array sort 0 0.0\nboundary m m m\n"
                     "newton off\ncommunicate single vel yes\nregion box block -0.1 0.1 -0.1 0.1 -0.1 0.1 units box\n"
                     "create_box 1 box\n" + atom(1, 0.0) + bead
                     + "variable big equal 1e308*10\nfix push all addforce v_big 0 0\n"
                     + "fix integ all nve/sphere\nfix guard all guard/blowup\ntimestep 1e-5\nrun 10\n"),
        "refused": (header() + materials(1000.0) + atom(1, -0.005) + atom(1, 0.005) + bead
                    + "fix vac all vacuum/contact kbase 1000 gain 20 level 1\n"
                    + "fix integ all nve/sphere\ntimestep 1e-2\nrun 5\n"),
        "failed": (header(box=(-0.05, 0.05) * 3, sort=False, neighbor=0.001) + "pair_style none\n"
                   + atoms(1, [(0, 0, 0), (0.01, 0, 0), (0.02, 0, 0)]) + bead
                   + "fix core all chain/kelvinvoigt kbond 1e-6 cbond 0\n"
                   + "set atom 3 vx 50\nfix integ all nve\ntimestep 1e-4\n"
                   + "thermo_modify lost ignore\nthermo 10\nrun 100\n"),
    }
    assert set(decks) == set(runner.STOP_STATUSES)
    for status, deck in decks.items():
        run = run_deck(deck, expect_ok=False)
        assert run.returncode != 0, status
        assert runner._classify(run.returncode, run.error, {}, {}) == status, run.error


def test_launch_environment_keeps_your_own_mpi_settings(monkeypatch):
    """The engine's Open MPI defaults fill only what the caller left unset: the isolated singleton
    for one rank only (under mpirun there is no singleton), and a user's OMPI_MCA_pml wins."""
    monkeypatch.delenv("OMPI_MCA_ess_singleton_isolated", raising=False)
    monkeypatch.setenv("OMPI_MCA_pml", "ucx")
    one, two = engine.launch_environment(1), engine.launch_environment(2)
    assert one["OMPI_MCA_ess_singleton_isolated"] == "1"
    assert "OMPI_MCA_ess_singleton_isolated" not in two
    assert one["OMPI_MCA_pml"] == two["OMPI_MCA_pml"] == "ucx"
