"""The section-law file and the Iwan elements that carry its hysteresis.

References: the file format's rules (each bad file named with its path and key); linear
interpolation between two piecewise-linear backbones written out by hand; Masing's rule
and its extended rules (a branch is the backbone scaled by two about its reversal; an
inner loop that closes rejoins the branch it left; a branch that reaches the backbone
follows it), evaluated from the backbone by hand along a path with nested reversals.
"""
import json

import numpy as np
import pytest

from postproc.errors import UserError
from postproc.newton import IwanSection, SectionLaw, SectionLawError, section_law_from_backbones
from postproc.newton.section_law import moment_on_backbone

# two backbones on different grids: a concave one and one whose slope rises once
K0, M0 = [0.0, 1.0, 2.5, 4.0], [0.0, 2.0, 3.5, 4.0]
K1, M1 = [0.0, 0.5, 3.0], [0.0, 3.0, 4.0]


def backbone_by_hand(k, m, kappa):
    """M(kappa) through the points, odd, the last slope continued (the file's rules written out)."""
    a = abs(kappa)
    if a <= k[-1]:
        val = np.interp(a, k, m)
    else:
        val = m[-1] + (m[-1] - m[-2]) / (k[-1] - k[-2]) * (a - k[-1])
    return np.sign(kappa) * val


def write_law(tmp_path, data, name="law.json"):
    path = tmp_path / name
    path.write_text(json.dumps(data) if not isinstance(data, str) else data)
    return path


def test_backbones_interpolate_linearly_in_v_at_equal_curvature(tmp_path):
    law = SectionLaw.load(write_law(tmp_path, {"curves": [
        {"vacuum_level": 1.0, "curvature_1_per_m": K1, "moment_N_m": M1},
        {"vacuum_level": 0.2, "curvature_1_per_m": K0, "moment_N_m": M0}]}))
    assert law.levels.tolist() == [0.2, 1.0]
    # points inside both grids, past the end of one and past the end of both, and negative
    kappas = np.array([0.3, 0.5, 1.7, 2.9, 3.5, 4.0, 7.25, -1.1, -6.0])
    for v in (0.2, 0.45, 0.8, 1.0):
        w = (v - 0.2) / 0.8
        expected = [(1 - w) * backbone_by_hand(K0, M0, k) + w * backbone_by_hand(K1, M1, k) for k in kappas]
        # exact: both are piecewise linear on the union of their points (1e-12: round-off)
        assert law.moment(kappas, v) == pytest.approx(expected, rel=1e-12, abs=1e-12)
    assert law.initial_stiffness(0.6).item() == pytest.approx(0.5 * 2.0 + 0.5 * 6.0, rel=1e-12)
    # the file round-trips, and the builder from arrays gives the same law
    again = SectionLaw.load(law.write(tmp_path / "again.json"))
    built = section_law_from_backbones([(0.2, np.array(K0), np.array(M0)), (1.0, K1, M1)])
    for other in (again, built):
        assert other.to_dict() == law.to_dict()


def test_one_curve_applies_to_every_level_and_levels_outside_the_curves_are_refused(tmp_path):
    one = SectionLaw.from_dict({"curves": [{"vacuum_level": 0.7, "curvature_1_per_m": K0, "moment_N_m": M0}]})
    assert one.moment([1.7, 1.7, 1.7], [0.0, 0.7, 1.0]) == pytest.approx([backbone_by_hand(K0, M0, 1.7)] * 3)
    two = section_law_from_backbones([(0.5, K0, M0), (1.0, K1, M1)], source="cell.json")
    with pytest.raises(SectionLawError, match=r"cell\.json: the curves cover vacuum levels 0.5 \.\. 1; vacuum level 0.25"):
        two.backbones_at(np.array([0.25, 0.75]))
    with pytest.raises(SectionLawError, match=r"must lie in \[0, 1\]"):
        one.backbones_at(1.5)


GOOD = {"vacuum_level": 1.0, "curvature_1_per_m": [0.0, 1.0, 2.0], "moment_N_m": [0.0, 1.0, 1.5]}


def _with(**changes):
    curve = dict(GOOD)
    for key, value in changes.items():
        if value is None:
            curve.pop(key)
        else:
            curve[key] = value
    return {"curves": [dict(GOOD), curve]} if "vacuum_level" not in changes else {"curves": [curve]}


BAD_FILES = [
    ("decreasing curvature", _with(curvature_1_per_m=[0.0, 2.0, 1.0], vacuum_level=0.5),
     r"curves\[0\]\.curvature_1_per_m\[2\]' = 1 after 2: the curvature must increase"),
    ("negative moment", _with(moment_N_m=[0.0, 1.0, -0.5], vacuum_level=0.5),
     r"curves\[0\]\.moment_N_m\[2\]' = -0.5 is negative"),
    ("level above 1", _with(vacuum_level=1.2), r"curves\[0\]\.vacuum_level' = 1.2 is outside \[0, 1\]"),
    ("level below 0", _with(vacuum_level=-0.1), r"curves\[0\]\.vacuum_level' = -0.1 is outside \[0, 1\]"),
    ("missing level", {"curves": [{"curvature_1_per_m": [0, 1], "moment_N_m": [0, 1]}]},
     r"missing key 'curves\[0\]\.vacuum_level'"),
    ("missing curvature", {"curves": [dict(GOOD), {"vacuum_level": 0.5, "moment_N_m": [0, 1]}]},
     r"missing key 'curves\[1\]\.curvature_1_per_m'"),
    ("missing moment", {"curves": [{"vacuum_level": 0.5, "curvature_1_per_m": [0, 1]}]},
     r"missing key 'curves\[0\]\.moment_N_m'"),
    ("missing curves", {"curve": []}, r"missing key 'curves'"),
    ("NaN", '{"curves": [{"vacuum_level": 1.0, "curvature_1_per_m": [0, NaN], "moment_N_m": [0, 1]}]}',
     r"curves\[0\]\.curvature_1_per_m\[1\]' = nan is not a finite number"),
    ("Infinity", '{"curves": [{"vacuum_level": 1.0, "curvature_1_per_m": [0, 1], "moment_N_m": [0, Infinity]}]}',
     r"curves\[0\]\.moment_N_m\[1\]' = inf is not a finite number"),
    ("null", {"curves": [{"vacuum_level": None, "curvature_1_per_m": [0, 1], "moment_N_m": [0, 1]}]},
     r"curves\[0\]\.vacuum_level' must be a number, got None"),
    ("one point", _with(curvature_1_per_m=[0.0], moment_N_m=[0.0], vacuum_level=0.5),
     r"curves\[0\]\.curvature_1_per_m' has 1 point\(s\): a backbone needs at least 2"),
    ("first point off zero", _with(curvature_1_per_m=[0.1, 1.0, 2.0], vacuum_level=0.5),
     r"curves\[0\]': the first point is \(0.1, 0\); a backbone starts at zero"),
    ("first moment off zero", _with(moment_N_m=[0.2, 1.0, 2.0], vacuum_level=0.5),
     r"curves\[0\]': the first point is \(0, 0.2\)"),
    ("lengths differ", _with(moment_N_m=[0.0, 1.0], vacuum_level=0.5),
     r"'curves\[0\]\.curvature_1_per_m' and 'curves\[0\]\.moment_N_m' have 3 and 2 points"),
    ("zero first slope", _with(moment_N_m=[0.0, 0.0, 1.0], vacuum_level=0.5),
     r"curves\[0\]\.moment_N_m\[1\]' = 0: the first slope"),
    ("same level twice", {"curves": [dict(GOOD), dict(GOOD)]}, r"two curves have the same 'vacuum_level'"),
    ("empty curves", {"curves": []}, r"key 'curves' is empty"),
    ("not JSON", '{"curves": [', r"not JSON \(line 1"),
]


@pytest.mark.parametrize("what,content,message", BAD_FILES, ids=[b[0] for b in BAD_FILES])
def test_bad_law_files_are_named_with_the_file_and_the_key(tmp_path, what, content, message):
    path = write_law(tmp_path, content, f"bad_{what.replace(' ', '_')}.json")
    with pytest.raises(SectionLawError, match=message) as info:
        SectionLaw.load(path)
    assert str(info.value).startswith(str(path)) or str(path) in str(info.value)
    assert isinstance(info.value, UserError) and isinstance(info.value, ValueError)


def test_a_missing_law_file_is_named(tmp_path):
    with pytest.raises(SectionLawError, match=r"section law .*nope\.json: cannot read it"):
        SectionLaw.load(tmp_path / "nope.json")


# ---------------------------------------------------------------------------------- Iwan elements
def _section(k, m):
    return IwanSection(np.array(k, dtype=float), np.array([m], dtype=float))


def _drive(section, path):
    """Moments along a curvature path, committed point by point (each step monotonic)."""
    out = []
    for kappa in path:
        m, _ = section.response(np.array([kappa]))
        section.commit(np.array([kappa]))
        out.append(m[0])
    return np.array(out)


@pytest.mark.parametrize("k,m", [(K0, M0), (K1, M1), ([0.0, 1.0, 2.0, 3.0], [0.0, 1.0, 3.0, 3.5])],
                         ids=["concave", "two-segment", "slope rises then falls"])
def test_iwan_elements_follow_the_backbone_exactly(k, m):
    section = _section(k, m)
    pts = np.concatenate([np.linspace(0, k[-1], 7)[1:], k[1:], [k[-1] * 1.7]])
    pts.sort()
    got = _drive(section, pts)
    # the breakpoints and any point between: the backbone (1e-12: round-off of a few sums)
    assert got == pytest.approx([backbone_by_hand(k, m, x) for x in pts], rel=1e-12)
    assert section.initial_slope[0] == pytest.approx(m[1] / k[1], rel=1e-14)


@pytest.mark.parametrize("k,m", [(K0, M0), ([0.0, 1.0, 2.0, 3.0], [0.0, 1.0, 3.0, 3.5])],
                         ids=["concave", "slope rises then falls"])
def test_iwan_elements_give_masing_branches_and_their_memory(k, m):
    """Path 0 -> a -> b -> c -> past b -> past a -> -e, checked against Masing's rule by hand."""
    B = lambda x: backbone_by_hand(k, m, x)  # noqa: E731
    a, b, c = 3.1, -0.9, 1.4           # a on the backbone; b, c inside the first unloading's range
    section = _section(k, m)
    _drive(section, np.linspace(0, a, 9)[1:])
    Ma = B(a)

    def down_from_a(x):
        return Ma - 2 * B((a - x) / 2)
    branch1 = np.linspace(a, b, 12)[1:]
    assert _drive(section, branch1) == pytest.approx([down_from_a(x) for x in branch1], rel=1e-12, abs=1e-12)
    Mb = down_from_a(b)
    branch2 = np.linspace(b, c, 10)[1:]
    assert _drive(section, branch2) == pytest.approx([Mb + 2 * B((x - b) / 2) for x in branch2], rel=1e-12)
    Mc = Mb + 2 * B((c - b) / 2)
    # down from c: its own branch until b, where the inner loop b-c closes; then the branch from a again
    inner = np.linspace(c, b, 8)[1:]
    assert _drive(section, inner) == pytest.approx([Mc - 2 * B((c - x) / 2) for x in inner], rel=1e-12, abs=1e-12)
    rejoined = np.linspace(b, -1.8, 6)[1:]
    assert _drive(section, rejoined) == pytest.approx([down_from_a(x) for x in rejoined], rel=1e-12)
    d, Md = -1.8, down_from_a(-1.8)
    up = np.linspace(d, a, 9)[1:]
    assert _drive(section, up) == pytest.approx([Md + 2 * B((x - d) / 2) for x in up], rel=1e-12)
    beyond = np.linspace(a, 5.0, 5)[1:]              # past a: back on the backbone
    assert _drive(section, beyond) == pytest.approx([B(x) for x in beyond], rel=1e-12)
    # a full reversal from e = 5: the branch meets the negative backbone at -e and follows it
    reverse = np.linspace(5.0, -7.0, 25)[1:]
    expect = [B(5.0) - 2 * B((5.0 - x) / 2) if x >= -5.0 else B(x) for x in reverse]
    assert _drive(section, reverse) == pytest.approx(expect, rel=1e-12, abs=1e-12)


def test_iwan_energy_is_the_potential_of_the_moment_and_the_tangent_its_slope():
    rng = np.random.default_rng(3)
    section = IwanSection(np.array(K0), np.array([M0, [0.0, 1.0, 1.6, 1.8]]))
    section.restore(rng.uniform(-1.5, 1.5, section.plastic.shape))
    for kappa in rng.uniform(-6, 6, (20, 2)):
        h = 1e-6
        m, c = section.response(kappa)
        dW = (section.energy(kappa + h) - section.energy(kappa - h)) / (2 * h)
        dM = (section.response(kappa + h)[0] - section.response(kappa - h)[0]) / (2 * h)
        # central differences of a piecewise quadratic: exact but for round-off and a kink within h
        assert dW == pytest.approx(m, rel=1e-7, abs=1e-8)
        assert dM == pytest.approx(c, rel=1e-6, abs=1e-6)
