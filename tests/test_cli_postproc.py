"""`jamrod analyze|plot|compare`: outputs, exit codes and one-line messages on bad input; plot data."""
from __future__ import annotations

import json

import numpy as np
import pytest

from jamrod.cli import main
from test_analysis import core_frame, write_run

PNG = b"\x89PNG\r\n\x1a\n"


def one_line_error(capsys):
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err
    return err


def test_analyze_writes_summary_and_prints_it(tmp_path, capsys):
    d = write_run(tmp_path / "3d_unjammed")
    assert main(["analyze", str(d)]) == 0
    out = capsys.readouterr().out
    s = json.loads((d / "summary.json").read_text())
    assert s["tip_y_mean_last"] == pytest.approx(np.mean([core_frame(k)[-1, 1] for k in (3, 4)]), rel=1e-14)
    assert out.startswith("3d_unjammed: status ok, 5 frames") and f"{s['tip_y_mean_last']:.4g}" in out


@pytest.mark.parametrize("cmd", ["analyze", "plot", "compare"])
def test_help(cmd, capsys):
    with pytest.raises(SystemExit) as exc:
        main([cmd, "--help"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.startswith(f"usage: jamrod {cmd}")


@pytest.mark.parametrize("cmd", ["analyze", "plot", "compare"])
def test_missing_folder(cmd, tmp_path, capsys):
    assert main([cmd, str(tmp_path / "nope")]) == 1
    err = one_line_error(capsys)
    assert err == f"jamrod {cmd}: error: {tmp_path / 'nope'}: no such run folder"


def test_folder_without_params(tmp_path, capsys):
    (tmp_path / "r").mkdir()
    assert main(["analyze", str(tmp_path / "r")]) == 1
    assert one_line_error(capsys) == (f"jamrod analyze: error: {tmp_path / 'r'}: not a run folder: it has none of "
                                      "params.json, run.json, summary.json (`jamrod run` writes them)")
    (tmp_path / "r" / "run.json").write_text("{}")  # a run folder without its params.json: that file named
    assert main(["analyze", str(tmp_path / "r")]) == 1
    assert one_line_error(capsys).endswith(f"{tmp_path / 'r' / 'params.json'}: no such file")


def test_unreadable_dump_names_file_and_line(tmp_path, capsys):
    d = write_run(tmp_path / "r")
    lines = (d / "dump.atoms").read_text().splitlines(keepends=True)
    lines[10] = "3 1 0.1 zero 0.0 0.005 0\n"
    (d / "dump.atoms").write_text("".join(lines))
    assert main(["analyze", str(d)]) == 1
    assert one_line_error(capsys) == f"jamrod analyze: error: {d / 'dump.atoms'}: line 11: expected 7 numbers, " \
                                     "found '3 1 0.1 zero 0.0 0.005 0'"


@pytest.mark.parametrize("column,replacement", [("type", "mol"), ("x", "q")])
def test_dump_without_needed_column(tmp_path, capsys, column, replacement):
    d = write_run(tmp_path / "r")
    text = (d / "dump.atoms").read_text()
    header = "ITEM: ATOMS id type x y z radius f_extra"
    (d / "dump.atoms").write_text(text.replace(header, header.replace(f" {column} ", f" {replacement} ")))
    for cmd in ("analyze", "plot"):
        assert main([cmd, str(d)]) == 1
        err = one_line_error(capsys)
        assert f"{d / 'dump.atoms'}: dump has no column '{column}'" in err, err


def test_plot_writes_png_figures(tmp_path, capsys):
    d = write_run(tmp_path / "3d_jammed")
    out = tmp_path / "figs"
    assert main(["plot", str(d), "-o", str(out)]) == 0
    names = {"final_3d.png", "centreline.png", "tip_y.png", "curvature.png", "energy.png"}
    assert {p.name for p in out.iterdir()} == names
    for name in names:
        assert (out / name).read_bytes()[:8] == PNG
    assert capsys.readouterr().out.count(".png") == 5


def test_compare_table_figures_and_stiffness(tmp_path, capsys):
    def flat(y):
        return lambda k: np.stack([np.arange(5) * 0.01, np.linspace(0, y, 5), np.zeros(5)], axis=1)
    lo = write_run(tmp_path / "lo", tip_force=(0, -0.1, 0), core=flat(-0.01))
    hi = write_run(tmp_path / "hi", tip_force=(0, -0.2, 0), core=flat(-0.03))
    assert main(["compare", str(lo), str(hi), "--stiffness", "-o", str(tmp_path / "cmp")]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].split()[:3] == ["case", "status", "tip_y_last"]
    assert out[1].split()[:3] == ["lo", "ok", "-0.01"] and out[2].split()[:3] == ["hi", "ok", "-0.03"]
    assert out[3] == "k_eff = 5 N/m"
    for name in ("final_3d.png", "centreline.png", "tip_y.png", "curvature.png", "bond_energy.png"):
        assert (tmp_path / "cmp" / name).read_bytes()[:8] == PNG
    assert main(["compare", str(lo), "--stiffness", "--no-plots"]) == 1
    assert "exactly two run folders" in one_line_error(capsys)


def test_plot_functions_draw_the_data(tmp_path):
    from postproc import plots

    a = write_run(tmp_path / "a")
    ax = plots.plot_tip_y([a])
    np.testing.assert_allclose(ax.lines[0].get_ydata(), [core_frame(k)[-1, 1] for k in range(5)], atol=1e-15)
    ax = plots.plot_curvature([a])
    c = 0.01 * 1.04
    np.testing.assert_allclose(ax.lines[0].get_ydata(), 2 * np.tan(np.arcsin(c / 0.1)) / 0.01, rtol=1e-12)
    np.testing.assert_allclose(ax.lines[0].get_xdata(), [0.01, 0.02, 0.03], rtol=1e-12)
    # half-jammed: the soft/stiff boundary is marked at params.json vacuum.boundary_x
    p = json.loads((a / "params.json").read_text())
    p["vacuum"] = {"model": "contact", "profile": "half", "level_proximal": 0, "level_distal": 1, "boundary_x": 0.02}
    (a / "params.json").write_text(json.dumps(p))
    ax = plots.plot_curvature([a])
    assert ax.lines[1].get_xdata()[0] == 0.02


def test_sweep_plot(tmp_path):
    import pandas as pd

    from postproc import plots

    pd.DataFrame({"v": [1.0, 0.0, 0.5], "tip_y_mean_last": [-0.01, -0.03, -0.02], "k_eff": [4, 1, 2]}) \
        .to_csv(tmp_path / "sweep.csv", index=False)
    assert main(["plot", str(tmp_path)]) == 0
    assert (tmp_path / "sweep.png").read_bytes()[:8] == PNG
    fig = plots.plot_sweep(tmp_path / "sweep.csv")
    np.testing.assert_array_equal(fig.axes[1].lines[0].get_ydata(), [1, 2, 4])  # sorted by v
    pd.DataFrame({"v": [0.0]}).to_csv(tmp_path / "bad.csv", index=False)
    with pytest.raises(Exception, match=r"bad\.csv: sweep table has no column 'tip_y_mean_last'"):
        plots.plot_sweep(tmp_path / "bad.csv")
