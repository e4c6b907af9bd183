"""Tests of lazyveh_ctrl.roads and lazyveh_ctrl.core.geometry (Sect. 1.3.3)."""

import doctest
import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad
from scipy.optimize import brentq

from lazyveh_ctrl import roads
from lazyveh_ctrl.core import geometry
from lazyveh_ctrl.errors import CurvatureDiscontinuityWarning, RoadDefinitionError
from lazyveh_ctrl.report import chapter_printed
from lazyveh_ctrl.roads import (
    Arc,
    Clothoid,
    Line,
    Road,
    Start,
    chapter_construction,
    chapter_road_1,
    chapter_road_2,
)

HYP = settings(derandomize=True, deadline=None, max_examples=40)


def quad_position(theta0, kappa0, rate, u):
    """Independent path: integrate cos/sin of the heading polynomial."""

    def th(v):
        return theta0 + kappa0 * v + 0.5 * rate * v * v

    opts = {"epsabs": 1e-12, "epsrel": 1e-12, "limit": 200}
    return (
        quad(lambda v: math.cos(th(v)), 0.0, u, **opts)[0],
        quad(lambda v: math.sin(th(v)), 0.0, u, **opts)[0],
    )


# -- exactness against independent paths ---------------------------------------
@pytest.mark.parametrize(
    "k0, k1, length",
    [(0.0, 0.01, 80.0), (0.00625, 0.0125, 79.6), (-0.02, 0.03, 150.0), (0.05, -0.04, 60.0),
     (-0.01, -0.03, 200.0)],
)  # fmt: skip
def test_clothoid_matches_quad_of_heading(k0, k1, length):
    start = Start(3.0, -2.0, 0.4)
    road = Road([Clothoid(length, k0, k1)], start)
    rate = (k1 - k0) / length
    for u in (0.0, 0.3 * length, 0.77 * length, length):
        dx, dy = quad_position(0.4, k0, rate, u)
        x, y = road.position(u)
        assert x == pytest.approx(3.0 + dx, abs=1e-10)
        assert y == pytest.approx(-2.0 + dy, abs=1e-10)
        assert road.heading(u) == pytest.approx(0.4 + k0 * u + 0.5 * rate * u * u, abs=1e-13)
        assert road.curvature(u) == pytest.approx(k0 + rate * u, abs=1e-15)


@pytest.mark.parametrize("kappa", [0.01, -0.0125, 1e-14, 0.0])
def test_arc_matches_closed_form_circle(kappa):
    th0 = 0.7
    road = Road([Arc(300.0, kappa)], Start(1.0, 2.0, th0))
    s = np.linspace(0.0, 300.0, 31)
    x, y = road.position(s)
    if abs(kappa) < 1e-10:  # the closed form cancels; the line is within kappa s^2 / 2
        ex, ey = 1.0 + s * math.cos(th0), 2.0 + s * math.sin(th0)
    else:
        r = 1.0 / kappa
        ex = 1.0 + r * (np.sin(th0 + kappa * s) - math.sin(th0))
        ey = 2.0 - r * (np.cos(th0 + kappa * s) - math.cos(th0))
    np.testing.assert_allclose(x, ex, atol=1e-9)
    np.testing.assert_allclose(y, ey, atol=1e-9)


@pytest.mark.parametrize("rate", [1e-9, 1e-11, -1e-12, 1e-15])
def test_tiny_curvature_rate_has_no_cancellation(rate):
    k0, length = 0.01, 100.0
    road = Road([Clothoid(length, k0, k0 + rate * length)])
    for u in (37.0, length):
        dx, dy = quad_position(0.0, k0, rate, u)
        x, y = road.position(u)
        assert x == pytest.approx(dx, abs=1e-10)
        assert y == pytest.approx(dy, abs=1e-10)


@pytest.mark.parametrize("k0, rate, length", [(0.0, 7.85e-5, 80.0), (0.02, -3e-4, 150.0)])
def test_fresnel_and_quadrature_paths_agree(k0, rate, length):
    u = np.linspace(0.0, length, 7)
    fx, fy = geometry.piece_delta(0.3, k0, rate, length, u, method="fresnel")
    qx, qy = geometry.piece_delta(0.3, k0, rate, length, u, method="quadrature")
    np.testing.assert_allclose(fx, qx, atol=1e-11)
    np.testing.assert_allclose(fy, qy, atol=1e-11)


def test_parametric_clothoid_eqs_1_80_to_1_84():
    a, t0, t1 = 200.0, 0.3, 0.9
    seg = Clothoid.from_parametric(a, t0, t1)
    assert seg.length == pytest.approx(a * (t1 - t0), rel=1e-15)
    assert seg.curvature_start == pytest.approx(math.pi * t0 / a, rel=1e-15)
    assert seg.curvature_end == pytest.approx(math.pi * t1 / a, rel=1e-15)
    road = Road([seg], Clothoid.start_pose_parametric(a, t0))
    for t in (0.3, 0.5, 0.9):
        ex = a * quad(lambda u: math.cos(math.pi * u * u / 2), 0, t, epsabs=1e-14)[0]
        ey = a * quad(lambda u: math.sin(math.pi * u * u / 2), 0, t, epsabs=1e-14)[0]
        x, y = road.position(a * (t - t0))
        assert (x, y) == pytest.approx((ex, ey), abs=1e-10)
        assert road.heading(a * (t - t0)) == pytest.approx(math.pi * t * t / 2, abs=1e-13)
    with pytest.raises(RoadDefinitionError, match="t_end"):
        Clothoid.from_parametric(a, 0.5, 0.5)


# -- chapter road 1 -------------------------------------------------------------
# The chapter's printed numbers, from the report's data file; each is compared to
# half a unit of its last printed digit.
PRINTED = chapter_printed()


@pytest.mark.parametrize(
    "key",
    ["t1", "t2", "theta1", "theta2", "X_O1", "Y_O1", "X_O2", "Y_O2", "alpha0", "beta0"],
)  # fmt: skip
def test_chapter_road_1_printed_eqs_1_85_to_1_96(key):
    printed = PRINTED[f"road1_{key}"]
    exact = chapter_construction(1)[key]
    assert exact == pytest.approx(printed.value, abs=printed.half_unit + 1e-12)


def test_chapter_road_1_coincides_with_eqs_1_87_to_1_94():
    c = chapter_construction(1)
    road = chapter_road_1()
    a = c["a"]
    assert road.length == pytest.approx(a * (c["t3"] - c["t0"]), rel=1e-15)
    np.testing.assert_allclose(road.joins, [c["L_arc1"], c["L_arc1"] + c["L_clothoid"]])
    t = np.linspace(c["t1"], c["t2"], 9)
    x, y = road.position(a * (t - c["t0"]))
    ex, ey, _, _ = geometry.fresnel_point(a, t)
    np.testing.assert_allclose(x, ex, atol=1e-10)
    np.testing.assert_allclose(y, ey, atol=1e-10)
    for lo, hi, xo, yo, r, ang0 in [
        (c["t0"], c["t1"], c["X_O1"], c["Y_O1"], c["R1"], c["alpha0"]),
        (c["t2"], c["t3"], c["X_O2"], c["Y_O2"], c["R2"], c["beta0"]),
    ]:
        t = np.linspace(lo, hi, 11)
        x, y = road.position(a * (t - c["t0"]))
        np.testing.assert_allclose(x, xo + r * np.cos(a * t / r + ang0), atol=1e-9)
        np.testing.assert_allclose(y, yo + r * np.sin(a * t / r + ang0), atol=1e-9)
        s_mid = a * (0.5 * (lo + hi) - c["t0"])
        assert road.center_of_curvature(s_mid) == pytest.approx((xo, yo), abs=1e-9)


def test_chapter_roads_are_g2_without_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for road in (chapter_road_1(), chapter_road_2(), Road.from_preset("s-curve")):
            gaps = road.continuity()
            assert np.all(gaps.position_gap < 1e-9)
            assert np.all(np.abs(gaps.heading_gap) < 1e-12)
            assert np.all(np.abs(gaps.curvature_jump) < 1e-15)


# -- chapter road 2 -------------------------------------------------------------
def test_chapter_road_2_returns_to_y0_heading_2pi():
    c = chapter_construction(2)
    road = chapter_road_2(exit_length=150.0)
    x, y = road.position(road.length)
    assert y == pytest.approx(0.0, abs=1e-9)
    assert x == pytest.approx(c["X_end"] + 150.0, abs=1e-9)
    assert road.heading(road.length) == pytest.approx(2 * math.pi, abs=1e-12)
    assert geometry.wrap_angle(road.heading(road.length)) == pytest.approx(0.0, abs=1e-12)
    s_line = road.joins[-1]
    assert road.position(s_line) == pytest.approx((c["X_end"], 0.0), abs=1e-9)
    assert c["X_end"] == pytest.approx(2 * c["X_O"], rel=1e-15)
    assert c["t_end"] == pytest.approx(2 / math.pi, rel=1e-15)
    assert c["t_circle_end"] == pytest.approx(math.pi, rel=1e-14)


def test_chapter_road_2_is_mirror_symmetric_about_the_circle_axis():
    c = chapter_construction(2)
    road = chapter_road_2()
    span = 2 * c["L_clothoid"] + c["L_arc"]
    s = np.linspace(0.0, span, 101)
    x, y = road.position(s)
    xm, ym = road.position(span - s)
    np.testing.assert_allclose(x + xm, 2 * c["X_O"], atol=1e-9)
    np.testing.assert_allclose(y, ym, atol=1e-9)
    s_arc = c["L_clothoid"] + np.linspace(0.0, c["L_arc"], 7)
    xo, yo = road.center_of_curvature(s_arc)
    np.testing.assert_allclose(xo, c["X_O"], atol=1e-9)
    np.testing.assert_allclose(yo, c["Y_O"], atol=1e-9)


def test_chapter_road_2_printed_centre_is_the_spirals_own_centre_at_t_0_64():
    # ERRATA: (63.13, 106.23) of eqs. (1.102)-(1.103) follows from eq. (1.99) on the
    # spiral at the rounded t = 0.64 (radius a / (pi t) = 99.47 m), not from R = 100.
    def close(x, key):
        printed = PRINTED[f"road2_{key}"]
        return x == pytest.approx(printed.value, abs=printed.half_unit + 1e-12)

    a, t = 200.0, PRINTED["road2_t_end"].value
    x, y, th, k = geometry.fresnel_point(a, t)
    assert 1 / k == pytest.approx(99.47, abs=0.005)
    assert close(x - math.sin(th) / k, "X_O")
    assert close(y + math.cos(th) / k, "Y_O")
    c = chapter_construction(2)
    for key in ("t_end", "phi_0", "t_circle_end", "t_line"):
        assert close(c[key], key), key
    # The construction is not the print where the print is a misprint.
    for key in ("X_O", "Y_O", "X_end"):
        assert PRINTED[f"road2_{key}"].kind == "misprint"
        assert not close(c[key], key), key


# -- projection -------------------------------------------------------------------
@pytest.mark.parametrize("name", ["chapter-road-1", "s-curve"])
@pytest.mark.parametrize("d", [-4.0, 0.0, 2.5])
def test_projection_recovers_normal_offset(name, d):
    road = Road.from_preset(name)
    s = np.linspace(5.0, road.length - 5.0, 37)
    x, y = road.position(s)
    th = road.heading(s)
    px, py = x - d * np.sin(th), y + d * np.cos(th)
    p = road.project(px, py, s_guess=s + 7.0, psi=th + 0.1)
    np.testing.assert_allclose(p.s, s, atol=1e-9)
    np.testing.assert_allclose(p.lateral_offset, d, atol=1e-9)
    np.testing.assert_allclose(p.heading_error, 0.1, atol=1e-12)
    # Without a guess the nearest point wins; road 1's R2 arc comes back within
    # about 4 m of its clothoid start (and crosses it near s = 291 m), so there it lies
    # on the other branch, strictly nearer.
    g = road.project(px, py)
    gx, gy = road.position(g.s)
    dist = np.hypot(px - gx, py - gy)
    assert np.all(dist <= abs(d) + 1e-9)
    np.testing.assert_allclose(np.abs(g.lateral_offset), dist, atol=1e-9)
    same = np.abs(g.s - s) < 1.0
    assert same.sum() >= len(s) - 2
    assert np.all(dist[~same] < abs(d) - 0.1)
    np.testing.assert_allclose(g.lateral_offset[same], d, atol=1e-9)


def test_projection_on_road_2_self_crossing_needs_s_guess():
    c = chapter_construction(2)
    road = chapter_road_2()
    span = 2 * c["L_clothoid"] + c["L_arc"]
    s_in = brentq(lambda s: road.position(s)[0] - c["X_O"], 1.0, c["L_clothoid"])
    s_out = span - s_in  # the exit clothoid passes the same point
    assert road.position(s_out) == pytest.approx(road.position(s_in), abs=1e-9)
    th = road.heading(s_out + 0.5)
    x, y = road.position(s_out + 0.5)
    d = 0.8
    px, py = x - d * math.sin(th), y + d * math.cos(th)
    p_out = road.project(px, py, s_guess=s_out + 3.0)
    assert p_out.s == pytest.approx(s_out + 0.5, abs=1e-9)
    assert p_out.lateral_offset == pytest.approx(d, abs=1e-9)
    p_in = road.project(px, py, s_guess=s_in)
    assert abs(p_in.s - s_in) < 5.0  # the other branch, near the entry clothoid
    assert p_out.heading_error is None


def test_projection_past_the_ends_uses_the_tangent_extension():
    road = Road([Arc(50.0, 0.02)])
    p = road.project(-3.0, 1.0)
    assert p.s == pytest.approx(-3.0, abs=1e-12)
    assert p.lateral_offset == pytest.approx(1.0, abs=1e-12)
    assert road.curvature(-3.0) == 0.0


def test_heading_error_is_wrapped():
    road = Road([Line(10.0)])
    p = road.project([5.0], [0.0], psi=[2 * math.pi + 0.2])
    np.testing.assert_allclose(p.heading_error, 0.2, atol=1e-12)


# -- continuity and validation --------------------------------------------------
def test_curvature_jump_warns_naming_join_and_jump():
    with pytest.warns(CurvatureDiscontinuityWarning, match=r"join 0 .*s = 10 m.*jump 0\.1"):
        road = Road([Line(10.0), Arc(10.0, 0.1)])
    gaps = road.continuity()
    assert gaps.curvature_jump == pytest.approx([0.1])
    assert gaps.position_gap == pytest.approx([0.0], abs=1e-12)
    assert gaps.heading_gap == pytest.approx([0.0], abs=1e-15)
    xo, yo = road.center_of_curvature([5.0, 15.0])
    assert np.isnan(xo[0]) and np.isnan(yo[0])
    assert math.hypot(xo[1] - road.position(15.0)[0], yo[1] - road.position(15.0)[1]) == (
        pytest.approx(10.0)
    )


@pytest.mark.parametrize(
    "make, match",
    [(lambda: Line(0.0), r"length must be between 0.001 and 1e\+06 m, got 0\.0"),
     (lambda: Line(-1.0), "length"),
     (lambda: Line(float("nan")), "length"),
     (lambda: Arc(5.0, float("inf")), "curvature must be between -1000 and 1000 1/m, got inf"),
     (lambda: Clothoid(5.0, "0", 0.1), "curvature_start must be a real number"),
     (lambda: Line(True), "length must be a real number"),
     (lambda: Start(heading=float("nan")), "heading"),
     (lambda: Road([]), "at least one segment"),
     (lambda: Road([Line(1.0), 3.0]), r"segments\[1\]"),
     (lambda: Road.from_preset("nope"), "road preset"),
     (lambda: chapter_construction(3), "which"),
     (lambda: Line(1e308), r"length must be between 0.001 and 1e\+06 m, got 1e\+308"),
     (lambda: Line(1e12), "length must be between"),
     (lambda: Line(10**400), "length must be between"),
     (lambda: Arc(5.0, 1e300), "curvature must be between -1000 and 1000 1/m"),
     (lambda: Start(x=1e308), "x must be between -1e\\+09 and 1e\\+09 m"),
     (lambda: Road([Line(1e6)] * 11), r"add up to 1.1e\+07 m, above the longest road 1e\+07 m")],
)  # fmt: skip
def test_invalid_definitions_raise(make, match):
    with pytest.raises(RoadDefinitionError, match=match):
        make()


GOOD_HEAD = 'name = "x"\n[[segments]]\ntype = "line"\nlength = 10.0\n'


@pytest.mark.parametrize(
    "text, match",
    [(GOOD_HEAD + '[[segments]]\ntype = "spiral"\nlength = 5.0\n', r"segments\[1\]: type"),
     (GOOD_HEAD + '[[segments]]\ntype = "arc"\nlength = 5.0\ncurvature = 0.1\nfoo = 1\n',
      r"segments\[1\] \(arc\): unknown key.*foo"),
     (GOOD_HEAD + '[[segments]]\ntype = "arc"\nlength = -5.0\ncurvature = 0.1\n',
      r"segments\[1\]: Arc: length must be between 0.001 and 1e\+06 m, got -5\.0"),
     (GOOD_HEAD + '[[segments]]\ntype = "arc"\nlength = 0\ncurvature = 0.1\n',
      r"segments\[1\]: Arc: length"),
     (GOOD_HEAD + '[[segments]]\ntype = "arc"\nlength = nan\ncurvature = 0.1\n',
      r"segments\[1\]: Arc: length must be between"),
     (GOOD_HEAD + '[[segments]]\ntype = "arc"\nlength = 5.0\ncurvature = inf\n',
      r"segments\[1\]: Arc: curvature must be between -1000 and 1000 1/m, got inf"),
     (GOOD_HEAD + '[[segments]]\ntype = "arc"\nlength = "5"\ncurvature = 0.1\n',
      r"segments\[1\]: Arc: length must be a real number"),
     (GOOD_HEAD + '[[segments]]\ntype = "arc"\nlength = true\ncurvature = 0.1\n',
      r"segments\[1\]: Arc: length must be a real number"),
     (GOOD_HEAD + '[[segments]]\ntype = "clothoid"\nlength = 5.0\ncurvature_start = 0.1\n',
      r"segments\[1\] \(clothoid\): missing field.*curvature_end"),
     (GOOD_HEAD + "[[segments]]\nlength = 5.0\n", r"segments\[1\]: type"),
     ('name = "x"\nsegments = []\n', "at least one segment"),
     ('name = "x"\n', "at least one segment"),
     ("segments = [1.0]\n", r"segments\[0\]: must be a table"),
     ('color = "red"\n' + GOOD_HEAD[11:], "unknown top-level key.*color"),
     ("name = 3\n" + GOOD_HEAD[11:], "name must be a string"),
     ("[start]\nz = 1.0\n" + GOOD_HEAD[11:], r"\[start\]: unknown key.*z"),
     ("[start]\nx = inf\n" + GOOD_HEAD[11:],
      r"\[start\]: Start: x must be between -1e\+09 and 1e\+09 m"),
     ("start = 1.0\n" + GOOD_HEAD[11:], r"\[start\] must be a table"),
     ("name = \n", "not valid TOML")],
)  # fmt: skip
def test_bad_toml_files_raise_naming_file_index_field(tmp_path, text, match):
    path = tmp_path / "bad-road.toml"
    path.write_text(text)
    with pytest.raises(RoadDefinitionError, match=match) as info:
        Road.from_toml(path)
    assert "bad-road.toml" in str(info.value)


def test_good_toml_with_integer_values_and_default_start(tmp_path):
    path = tmp_path / "r.toml"
    path.write_text('[[segments]]\ntype = "arc"\nlength = 5\ncurvature = 0\n')
    road = Road.from_toml(path)
    assert road == Road([Arc(5.0, 0.0)])
    assert road.start == Start(0.0, 0.0, 0.0) and road.name == ""


def test_an_arc_in_a_file_takes_its_signed_radius(tmp_path):
    # The new user's file: a 250 m right-hand bend, then an 80 m left-hander, as radii.
    path = tmp_path / "r.toml"
    path.write_text('[[segments]]\ntype = "arc"\nlength = 100.0\nradius = -250.0\n'
                    '[[segments]]\ntype = "clothoid"\nlength = 20.0\n'
                    'curvature_start = -0.004\ncurvature_end = 0.0125\n'
                    '[[segments]]\ntype = "arc"\nlength = 50\nradius = 80\n')
    road = Road.from_toml(path)
    assert road.segments[::2] == (Arc(100.0, -1 / 250.0), Arc(50.0, 1 / 80.0))
    assert road.segments[0] == Arc.from_radius(100.0, -250.0)
    assert float(road.heading(100.0)) == pytest.approx(-100.0 / 250.0, rel=1e-14)  # turns right
    assert Road.from_toml(road.write_toml(tmp_path / "back.toml")) == road  # written as curvature


@pytest.mark.parametrize(
    "arc, match",
    [("curvature = 0.01\nradius = 100.0", r"segments\[1\] \(arc\): give exactly one of "
      r"curvature \[1/m\] and radius \[m\], got both"),
     ("radius = 0.0", r"segments\[1\]: Arc: radius must be finite with magnitude >= 0.001 m "
      r"\(negative turns right; a straight is a line\), got 0\.0"),
     ("radius = 1e-4", r"radius must be finite with magnitude >= 0.001 m"),
     ("radius = inf", r"radius must be finite"),
     ('radius = "100"', r"radius must be a real number \[m\]"),
     ("", r"missing field\(s\) \['curvature'\] \[1/m\] \(or radius \[m\]\)"),
     ("radius = 100.0\nfoo = 1", r"unknown key.*foo.*allowed: type, length, radius, bank$")],
)  # fmt: skip
def test_an_arc_needs_exactly_one_of_curvature_and_radius(tmp_path, arc, match):
    path = tmp_path / "bad-road.toml"
    path.write_text(GOOD_HEAD + f'[[segments]]\ntype = "arc"\nlength = 5.0\n{arc}\n')
    with pytest.raises(RoadDefinitionError, match=match):
        Road.from_toml(path)


def test_segments_count_from_0_in_messages_and_lookups(tmp_path):
    road = Road([Line(50.0), Clothoid(100.0, 0.0, 0.01), Arc(10.0, 0.01)])
    assert road.segment_index([-1.0, 0.0, 49.999, 50.0, 150.0, 155.0, 999.0]).tolist() == [
        0, 0, 0, 1, 2, 2, 2]
    assert road.segment_index(50.0) == 1 and np.ndim(road.segment_index(50.0)) == 0
    with pytest.warns(roads.CurvatureDiscontinuityWarning,
                      match=r"join 1 \(s = 150 m, segments\[1\] -> segments\[2\]\)"):
        Road([Line(50.0), Line(100.0), Arc(10.0, 0.01)])


# -- files, presets -------------------------------------------------------------
def test_toml_round_trip_is_exact(tmp_path):
    for road in (
        chapter_road_1(),
        chapter_road_2(),
        Road([Line(1 / 3)], Start(0.1, -1e-300, 7.0), 'q "uoted" \\ ü'),
    ):
        path = road.write_toml(tmp_path / "r.toml")
        back = Road.from_toml(path)
        assert back == road
        assert back.to_toml() == road.to_toml()


def fields(road):
    vals = [road.start.x, road.start.y, road.start.heading]
    for seg in road.segments:
        vals += [seg.length, seg.curvature_start, seg.curvature_end]
    return [type(s).__name__ for s in road.segments], np.array(vals)


@pytest.mark.parametrize(
    "name, build", [("chapter-road-1", chapter_road_1), ("chapter-road-2", chapter_road_2)]
)
def test_shipped_chapter_files_equal_the_builders(name, build):
    shipped, built = Road.from_preset(name), build()
    assert shipped.name == built.name == name
    kinds_a, vals_a = fields(shipped)
    kinds_b, vals_b = fields(built)
    assert kinds_a == kinds_b
    np.testing.assert_allclose(vals_a, vals_b, rtol=1e-13, atol=1e-13)


def test_presets_listed_and_loadable():
    assert {"chapter-road-1", "chapter-road-2", "s-curve"} <= set(roads.presets())
    for name in roads.presets():
        assert Road.from_preset(name).length > 0


def test_sample_and_vectorisation_shapes():
    road = chapter_road_1()
    smp = road.sample(ds=10.0)
    assert smp.s[0] == 0.0 and smp.s[-1] == road.length
    assert np.all(np.diff(smp.s) <= 10.0 + 1e-12)
    assert smp.x.shape == smp.kappa.shape == smp.s.shape
    s2 = smp.s.reshape(-1, 1)[:10].repeat(3, axis=1)
    assert road.position(s2)[0].shape == (10, 3)
    assert np.ndim(road.heading(3.0)) == 0


def test_docstring_examples_run():
    assert doctest.testmod(roads).failed == 0


# -- hypothesis invariants ------------------------------------------------------
curv = st.floats(-0.05, 0.05, allow_nan=False)
lengths = st.floats(1.0, 150.0, allow_nan=False)


@st.composite
def g2_roads(draw):
    n = draw(st.integers(1, 4))
    knots = draw(st.lists(curv, min_size=n + 1, max_size=n + 1))
    segs = []
    for i in range(n):
        length = draw(lengths)
        if draw(st.booleans()):
            segs.append(Clothoid(length, knots[i], knots[i + 1]))
        else:
            segs.append(Arc(length, knots[i]))
            knots[i + 1] = knots[i]
    heading = draw(st.floats(-4.0, 4.0))
    return Road(segs, Start(draw(st.floats(-100, 100)), draw(st.floats(-100, 100)), heading))


@HYP
@given(road=g2_roads(), frac=st.floats(0.0, 1.0))
def test_heading_derivative_is_curvature_and_unit_speed(road, frac):
    h = 1e-4
    s = h + frac * (road.length - 2 * h)
    x1, y1 = road.position(s - h)
    x2, y2 = road.position(s + h)
    th = road.heading(s)
    assert (x2 - x1) / (2 * h) == pytest.approx(math.cos(th), abs=2e-7)
    assert (y2 - y1) / (2 * h) == pytest.approx(math.sin(th), abs=2e-7)
    assert math.hypot(x2 - x1, y2 - y1) / (2 * h) == pytest.approx(1.0, abs=2e-7)
    dth = (road.heading(s + h) - road.heading(s - h)) / (2 * h)
    assert dth == pytest.approx(road.curvature(s), abs=1e-8)


@HYP
@given(road=g2_roads(), frac=st.floats(0.0, 1.0), d=st.floats(-3.0, 3.0))
def test_projection_inverts_normal_offset(road, frac, d):
    s = frac * road.length
    x, y = road.position(s)
    th = road.heading(s)
    p = road.project(x - d * math.sin(th), y + d * math.cos(th), s_guess=s + 1.0, window=5.0)
    assert p.s == pytest.approx(s, abs=1e-8)
    assert p.lateral_offset == pytest.approx(d, abs=1e-8)


@HYP
@given(road=g2_roads())
def test_mirrored_curvatures_mirror_the_road(road):
    def mirror(seg):
        if isinstance(seg, Clothoid):
            return Clothoid(seg.length, -seg.curvature_start, -seg.curvature_end)
        return Arc(seg.length, -seg.curvature)

    start = Start(0.0, 0.0, 0.0)
    a = Road(road.segments, start)
    b = Road([mirror(g) for g in road.segments], start)
    s = np.linspace(0.0, a.length, 23)
    xa, ya = a.position(s)
    xb, yb = b.position(s)
    np.testing.assert_allclose(xa, xb, atol=1e-9)
    np.testing.assert_allclose(ya, -yb, atol=1e-9)
    np.testing.assert_allclose(a.heading(s), -b.heading(s), atol=1e-12)


def test_many_curvature_jumps_give_one_warning():
    segs = [Arc(1.0, 0.01 * (1 + (i % 2))) for i in range(10_000)]
    with pytest.warns(CurvatureDiscontinuityWarning) as record:
        Road(segs, name="bumpy")
    assert len(record) == 1
    assert "at join 0 (s = 1 m" in str(record[0].message)
    assert "and 9,998 more joins" in str(record[0].message)


def test_non_utf8_files_are_refused(tmp_path):
    from lazyveh_ctrl import Vehicle
    from lazyveh_ctrl.errors import VehicleParameterError

    bad = tmp_path / "latin1.toml"
    bad.write_bytes('name = "Stra\u00dfe"\n'.encode("latin-1"))
    with pytest.raises(RoadDefinitionError, match="is not UTF-8 text"):
        Road.from_toml(bad)
    with pytest.raises(VehicleParameterError, match="is not UTF-8 text"):
        Vehicle.from_toml(bad)


def test_road_file_must_be_a_regular_small_file(tmp_path):
    with pytest.raises(RoadDefinitionError, match="is not a regular file"):
        Road.from_toml("/dev/zero")
    with pytest.raises(RoadDefinitionError, match="is not a regular file"):
        Road.from_toml(tmp_path)
    big = tmp_path / "big.toml"
    from lazyveh_ctrl.errors import MAX_FILE_BYTES

    big.write_bytes(b"#" * (MAX_FILE_BYTES + 1))
    with pytest.raises(RoadDefinitionError, match="above the limit"):
        Road.from_toml(big)


def test_vehicle_file_must_be_a_regular_file():
    from lazyveh_ctrl import Vehicle
    from lazyveh_ctrl.errors import VehicleParameterError

    with pytest.raises(VehicleParameterError, match="is not a regular file"):
        Vehicle.from_toml("/dev/zero")


# -- issue 18: memory before allocation, and the Road queries' errors ------------------------
def _ten_arcs(tmp_path, kind="arc"):
    """A 300-byte file of ten 1e6 m segments: a 1e7 m road, inside the length cap."""
    body = "".join(f'[[segments]]\ntype = "{kind}"\nlength = 1e6\n'
                   + ("curvature = 1e-3\n" if kind == "arc" else "") for _ in range(10))
    path = tmp_path / f"ten_{kind}s.toml"
    path.write_text(f'name = "ten {kind}s"\n' + body)
    return path


def _cli_error(capsys, argv):
    from lazyveh_ctrl.cli import main

    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and len(err.splitlines()) == 1, (code, out, err)
    return err


def test_a_1e7_m_road_with_follow_no_check_dies_with_memory_error(tmp_path, capsys):
    """Refused before the grid is made, naming the limit that was hit and the numbers."""
    import tracemalloc

    import lazyveh_ctrl.follow  # noqa: F401  (imported outside the traced span)

    road = _ten_arcs(tmp_path, "line")
    tracemalloc.start()
    err = _cli_error(capsys, ["follow", "--road", str(road), "--vx", "20", "--no-check"])
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert "the run would hold 65.2 GiB" in err and "5e+07 samples" in err, err
    assert "above the memory limit errors.MAX_BYTES = 1 GiB" in err, err
    assert peak < 50e6, peak  # nothing of the 5e7-sample grid was allocated


def test_memory_before_allocation_everywhere(tmp_path, capsys):
    """road check (constant speed and the limit profile), follow_road's dt, Road.sample's
    ds: each estimates its size and refuses with the limit and the number."""
    import tracemalloc

    from lazyveh_ctrl import Vehicle, follow_road
    from lazyveh_ctrl.errors import MAX_BYTES, ResultSizeError
    from lazyveh_ctrl.follow.setup import RUN_SAMPLE_BYTES

    _cli_error(capsys, ["road", "check", "--vx", "20", str(tmp_path / "none.toml")])
    arcs = str(_ten_arcs(tmp_path))
    tracemalloc.start()
    err = _cli_error(capsys, ["road", "check", arcs, "--vx", "20"])
    assert "the road check on road 'ten arcs' would hold 5.59 GiB (2e+07 samples" in err, err
    assert "above the memory limit errors.MAX_BYTES = 1 GiB" in err
    err = _cli_error(capsys, ["road", "check", arcs, "--speed-profile", "limit"])
    assert "the limit speed profile on road 'ten arcs' would hold 4.1 GiB" in err, err
    road = roads.chapter_road_2()
    with pytest.raises(ResultSizeError, match=r"the run would hold 566 GiB \(43.4383 s over "
                                              r"the 955.642 m road at steps of dt = 1e-07 s"):
        follow_road(Vehicle.from_preset("chapter"), road, 22.0, dt=1e-7)
    with pytest.raises(ResultSizeError, match=r"Road.sample on road 'chapter-road-2' would "
                                              r"hold 1.96e\+05 GiB \(9.56e\+11 samples"):
        road.sample(ds=1e-9)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 50e6, peak
    # the one limit, and the estimate against it: 566 GiB is 4.34e8 samples at 2 x 700 B
    assert MAX_BYTES == 2**30
    n_t = road.length / 22.0 / 1e-7 + 1 + 2 * road.joins.size
    assert n_t * RUN_SAMPLE_BYTES * 2 / 2**30 == pytest.approx(566, rel=1e-3)
    # just below the limit the same calls run
    assert road.sample(ds=road.length / 1000).s.size == 1001


def test_api_errors_that_escape_the_hierarchy_road_queries():
    """Road.project(1e300, 1e300) (IndexError), Road.evaluate("a") (ValueError),
    Road.project(nan) (ValueError) and Road.evaluate(nan) (returned nan): each a
    LazyVehError naming the argument, its unit, the value and what is allowed."""
    from lazyveh_ctrl.errors import LazyVehError, RoadQueryError

    road = roads.chapter_road_1()
    cases = [
        (lambda: road.project(1e300, 1e300), "x", "x must be finite with magnitude <= 1e+12 m, "
                                                   "got 1e+300"),
        (lambda: road.project(0.0, 1e300, s_guess=10.0), "y", "got 1e+300"),
        (lambda: road.evaluate("a"), "s", "s must be real numbers in m, got 'a'"),
        (lambda: road.project(math.nan, 0.0), "x", "got nan"),
        (lambda: road.evaluate(math.nan), "s", "s must be finite with magnitude <= 1e+12 m, "
                                                "got nan"),
        (lambda: road.evaluate([0.0, math.inf]), "s", "got inf at index [1]"),
        (lambda: road.curvature(True), "s", "got True"),
        (lambda: road.position([1, "a"]), "s", "real numbers in m"),
        (lambda: road.project(0.0, 0.0, s_guess=math.nan), "s_guess", "got nan"),
        (lambda: road.project(0.0, 0.0, psi="north"), "psi", "real numbers in rad"),
    ]
    for call, argument, words in cases:
        with pytest.raises(RoadQueryError) as info:
            call()
        assert isinstance(info.value, LazyVehError) and info.value.argument == argument
        assert words in str(info.value), str(info.value)
    with pytest.raises(RoadQueryError, match="shapes that broadcast"):
        road.project([0.0, 1.0], [0.0, 1.0, 2.0])
    # the limits themselves are queries: the tangent extension, the far point
    # (the nearest point of the whole road is the foot on its end tangent)
    far = road.project(1e12, 0.0)
    end = road.evaluate(road.length)
    c, s = math.cos(float(end.heading)), math.sin(float(end.heading))
    ex, ey = 1e12 - float(end.x), -float(end.y)
    assert far.s == pytest.approx(road.length + ex * c + ey * s, rel=1e-12)
    assert far.lateral_offset == pytest.approx(ey * c - ex * s, rel=1e-12)
    assert float(road.evaluate(road.length + 1e3).kappa) == 0.0  # the straight end tangent
    assert float(road.evaluate(road.length - 1.0).kappa) == pytest.approx(1 / 80)
    # a query at one arc length shows its values (the repr of 0-d arrays)
    assert repr(road.evaluate(5.0)).startswith("RoadSamples(s=5, x=")


# -- the exact projection (issue 19, item 3) ---------------------------------------------
def _hard_points(road, rng, n):
    """Points near and far (to 400 m) from random road points, and near the centres of
    curvature of the clothoids (there g'' = 1 - kappa d is about 0: the undecided case)."""
    s = rng.uniform(-40.0, road.length + 40.0, n)
    smp = road.evaluate(s)
    r = 400.0 * rng.uniform(0.0, 1.0, n) ** 2
    a = rng.uniform(-np.pi, np.pi, n)
    px, py = smp.x + r * np.cos(a), smp.y + r * np.sin(a)
    k = np.asarray(smp.kappa)
    bent = np.abs(k) > 1e-3
    to_centre = np.where(bent, 1.0 / np.where(bent, k, 1.0), 0.0) * rng.uniform(0.98, 1.02, n)
    i = np.flatnonzero(bent)[: n // 4]
    px[i] = smp.x[i] - to_centre[i] * np.sin(smp.heading[i])
    py[i] = smp.y[i] + to_centre[i] * np.cos(smp.heading[i])
    return px, py, s


def _dense_nearest(pieces, px, py, lo, hi, n):
    """Squared distance to the nearest of n samples evenly over [lo, hi] (ends included)."""
    grid = lo[:, None] + (hi - lo)[:, None] * np.linspace(0.0, 1.0, n)
    gx, gy, _, _ = geometry.evaluate(pieces, grid)
    return np.min((gx - px[:, None]) ** 2 + (gy - py[:, None]) ** 2, axis=1), grid[:, 1] - lo


def _check_nearest(pieces, px, py, s, d, lo, hi, n):
    # no sample nearer than the answer; the nearest sample no farther than the answer
    # allows: at an interior minimum G = |P - p|^2 has G' = 0 and G'' = 2 (1 - kappa d) <=
    # 2 (1 + kappa_max r), so the nearest sample (<= h/2 away) is within (h/2)^2 (1 +
    # kappa_max (r + h)) of it; a window's end is a sample
    x, y, _, _ = geometry.evaluate(pieces, s)
    g = (x - px) ** 2 + (y - py) ** 2
    g_dense, h = _dense_nearest(pieces, px, py, lo, hi, n)
    k_max = max(np.max(np.abs(pieces.kappa0)), np.max(np.abs(pieces.kappa0 + pieces.rate
                                                              * pieces.length)))
    assert np.all(g <= g_dense * (1.0 + 1e-12) + 1e-18)
    assert np.all(g_dense - g <= 0.25 * h**2 * (1.0 + k_max * (np.sqrt(g) + h)) + 1e-12 * g)
    assert np.all((s >= lo) & (s <= hi))
    # the offset is the distance to the foot point, signed by the side
    np.testing.assert_allclose(np.abs(d), np.sqrt(g), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("road", [chapter_road_1(), chapter_road_2()], ids=lambda r: r.name)
def test_projection_is_the_nearest_point_of_the_window_against_dense_sampling(road):
    rng = np.random.default_rng(19)
    px, py, s_guess = _hard_points(road, rng, 100)
    lo, hi = s_guess - 30.0, s_guess + 30.0
    p = road.project(px, py, s_guess=s_guess)
    _check_nearest(road.pieces, px, py, p.s, p.lateral_offset, lo, hi, 1501)
    # the whole road, with its end tangents: points within 150 m of the road have their
    # nearest point within 300 m of its ends
    near = np.hypot(px - road.position(s_guess)[0], py - road.position(s_guess)[1]) < 150.0
    g = road.project(px[near], py[near])
    lo = np.full(near.sum(), -300.0)
    _check_nearest(road.pieces, px[near], py[near], g.s, g.lateral_offset, lo,
                   lo + road.length + 600.0, 6001)


def test_projection_of_a_point_does_not_depend_on_the_batch():
    # every operation is per point: the same bits alone, in blocks of 7, in one call
    # (geometry.project and project_near, follow_road's far-off-road path, and
    # project_frame, the kernel's: so sweep records do not depend on chunk_size)
    road = chapter_road_2()
    rng = np.random.default_rng(858)
    px, py, s_guess = _hard_points(road, rng, 24)
    x0, y0, th0, _ = geometry.evaluate(road.pieces, s_guess)
    c, sn = np.cos(th0), np.sin(th0)
    e_x, e_y = (px - x0) * c + (py - y0) * sn, (py - y0) * c - (px - x0) * sn
    for call in (lambda i: geometry.project(road.pieces, px[i], py[i], s_guess[i] - 30.0,
                                            s_guess[i] + 30.0),
                 lambda i: geometry.project_near(road.pieces, px[i], py[i], s_guess[i]),
                 lambda i: geometry.project_frame(road.pieces, s_guess[i], e_x[i], e_y[i],
                                                  frame=(x0[i], y0[i], th0[i]))):
        whole = call(slice(None))
        for step in (1, 7):
            parts = [call(slice(i, i + step)) for i in range(0, px.size, step)]
            for a, b in zip(whole, zip(*parts, strict=True), strict=True):
                assert np.array_equal(a, np.concatenate(b))


def test_projection_at_the_window_end_and_on_an_arc_in_closed_form():
    # an arc of R = 50 m about (0, 50): the nearest point of the whole arc to a point at
    # angle a about the centre is at arc length R (a + pi/2); with a window that ends
    # before it, the window's end, the offset its distance
    road = Road([Arc(150.0, 0.02)])
    a = np.array([-1.2, -0.4, 0.3, 1.0])
    for rho in (20.0, 130.0):  # inside the circle, and beyond it
        px, py = rho * np.cos(a), 50.0 + rho * np.sin(a)
        p = road.project(px, py, s_guess=50.0 * (a + np.pi / 2), window=5.0)
        np.testing.assert_allclose(p.s, 50.0 * (a + np.pi / 2), rtol=1e-13)
        np.testing.assert_allclose(p.lateral_offset, 50.0 - rho, rtol=1e-13)
        end = road.project(px, py, s_guess=50.0 * (a + np.pi / 2) - 10.0, window=5.0)
        np.testing.assert_allclose(end.s, 50.0 * (a + np.pi / 2) - 5.0, rtol=1e-13)
        ex, ey = road.position(end.s)
        np.testing.assert_allclose(np.abs(end.lateral_offset), np.hypot(px - ex, py - ey),
                                   rtol=1e-13)
        assert np.all(np.sign(end.lateral_offset) == np.sign(50.0 - rho))


def test_projection_in_the_road_frame_matches_the_plane():
    # geometry.project_frame (the kernel's far-off-road cars: closed form on lines and arcs,
    # Newton on one clothoid in the frame at s_ref) against project of the same points
    road = chapter_road_2()
    rng = np.random.default_rng(20)
    s_ref = rng.uniform(-40.0, road.length + 40.0, 400)
    e_x, e_y = rng.uniform(-300.0, 300.0, (2, 400))
    e_y[:100] = rng.uniform(-3.0, 3.0, 100)
    x0, y0, th0, _ = geometry.evaluate(road.pieces, s_ref)
    px = x0 + e_x * np.cos(th0) - e_y * np.sin(th0)
    py = y0 + e_x * np.sin(th0) + e_y * np.cos(th0)
    ref = geometry.project(road.pieces, px, py, s_ref - 30.0, s_ref + 30.0)
    for frame in (None, (x0, y0, th0)):
        got = geometry.project_frame(road.pieces, s_ref, e_x, e_y, frame=frame)
        for a, b in zip(got, ref, strict=True):
            np.testing.assert_allclose(a, b, rtol=0.0, atol=1e-9)


@settings(derandomize=True, deadline=None, max_examples=10)
@given(road=g2_roads(), seed=st.integers(0, 2**16))
def test_projection_on_any_road_is_the_nearest_point_of_the_window(road, seed):
    # lines, arcs and clothoids of up to 0.05 1/m: the cut and the convexity bound hold
    # against dense sampling, near and far, and in the road frame
    rng = np.random.default_rng(seed)
    px, py, s_guess = _hard_points(road, rng, 12)
    lo, hi = s_guess - 30.0, s_guess + 30.0
    s, d, _ = geometry.project(road.pieces, px, py, lo, hi)
    _check_nearest(road.pieces, px, py, s, d, lo, hi, 2001)
    x0, y0, th0, _ = geometry.evaluate(road.pieces, s_guess)
    c, sn = np.cos(th0), np.sin(th0)
    e_x, e_y = (px - x0) * c + (py - y0) * sn, (py - y0) * c - (px - x0) * sn
    # (a point beyond the centre of curvature on the window's middle normal is as near
    # to both ends: either is the answer)
    got = geometry.project_frame(road.pieces, s_guess, e_x, e_y)
    _check_nearest(road.pieces, px, py, got[0], got[1], lo, hi, 2001)
    np.testing.assert_allclose(np.abs(got[1]), np.abs(d), rtol=1e-12, atol=1e-9)


def test_projection_where_the_distance_is_flat_along_a_long_stretch():
    # near the centre of a clothoid of tiny rate every interval stays undecided; the cut
    # goes on with a few per point, so the search stays cheap and still nearest
    road = Road([Clothoid(300.0, 0.01, 0.01 + 3e-7)])
    px, py = np.array([0.0, 1.0]), np.array([100.0, 99.0])
    g = road.project(px, py)
    _check_nearest(road.pieces, px, py, g.s, g.lateral_offset, np.full(2, -10.0),
                   np.full(2, 310.0), 6001)
