"""OpenDRIVE import and export (lazyveh_ctrl.opendrive), against closed forms and peers.

The peers (pyxodr, scenariogeneration with pyclothoids) are imported inside the tests
that need them: their import costs ~0.5 CPU-s.
"""

import contextlib
import math
import re

import numpy as np
import pytest
from scipy.integrate import quad

from lazyveh_ctrl import errors, opendrive, roads
from lazyveh_ctrl.errors import CurvatureDiscontinuityWarning, RoadDefinitionError
from lazyveh_ctrl.roads import Arc, Clothoid, Line, Road, Start

HEAD = '<?xml version="1.0"?>\n<OpenDRIVE><header revMajor="1" revMinor="6"/>'


def _file(tmp_path, body, name="r.xodr", lanes=""):
    path = tmp_path / name
    path.write_text(f'{HEAD}<road id="7" length="0" junction="-1"><planView>{body}'
                    f"</planView>{lanes}</road></OpenDRIVE>")
    return path


def _lanes(width_left="3.5 0 0 0", offset=None):
    a, b, c, d = width_left.split()
    off = "" if offset is None else f'<laneOffset s="0" a="{offset}" b="0" c="0" d="0"/>'
    return (f'<lanes>{off}<laneSection s="0"><left><lane id="2" type="driving"><width '
            f'sOffset="0" a="3" b="0" c="0" d="0"/></lane><lane id="1" type="driving">'
            f'<width sOffset="0" a="{a}" b="{b}" c="{c}" d="{d}"/></lane></left><center>'
            '<lane id="0" type="none"/></center><right><lane id="-1" type="driving"><width '
            'sOffset="0" a="3.5" b="0" c="0" d="0"/></lane></right></laneSection></lanes>')


def _designer_roads():
    return [roads.chapter_road_1(), roads.chapter_road_2(), Road.from_preset("s-curve"),
            Road.from_preset("lane-change")]


def test_round_trip_returns_the_same_pieces(tmp_path):
    for road in _designer_roads():
        path = road.to_opendrive(tmp_path / f"{road.name}.xodr", lane_width=3.25)
        imp = opendrive.read(path)
        assert imp.road.segments == road.segments  # bit for bit: lengths and curvatures
        assert imp.road.start == road.start
        assert all(p.exact for p in imp.pieces)
        assert [p.kind for p in imp.pieces] == [
            {"line": "line", "arc": "arc", "clothoid": "spiral"}[g.kind] for g in road.segments]
        s = np.linspace(0.0, road.length, 200)
        assert np.max(np.abs(np.subtract(imp.road.position(s), road.position(s)))) < 1e-9
        assert imp.max_error < 1e-9
    assert roads.from_opendrive(path).segments == road.segments


def test_export_is_opendrive_16_with_a_lane_each_way(tmp_path):
    import xml.etree.ElementTree as ET

    path = roads.chapter_road_1().to_opendrive(tmp_path / "r.xodr", lane_width=3.25)
    root = ET.parse(path).getroot()
    head = root.find("header")
    assert (head.get("revMajor"), head.get("revMinor")) == ("1", "6")
    lanes = root.findall("road/lanes/laneSection/*/lane")
    assert sorted((la.get("id"), la.get("type")) for la in lanes) == [
        ("-1", "driving"), ("0", "none"), ("1", "driving")]
    assert {w.get("a") for w in root.iter("width")} == {"3.25"}
    with pytest.raises(RoadDefinitionError, match="lane_width"):
        roads.chapter_road_1().to_opendrive(tmp_path / "x.xodr", lane_width=0.0)


def test_lane_centre_of_an_arc_keeps_the_circle(tmp_path):
    # lane 1 (d = 1.75 m left) of an R = 100 m left arc: a circle of R - d about the same centre
    with pytest.warns(CurvatureDiscontinuityWarning):  # line -> arc, as the reference line
        road = Road([Line(30.0), Arc(150.0, 0.01), Line(30.0)], Start(1.0, 2.0, 0.3))
    path = road.to_opendrive(tmp_path / "r.xodr", lane_width=3.5)
    with pytest.warns(CurvatureDiscontinuityWarning, match="lane 1"):
        lane = opendrive.read(path, lane_id=1)
    assert [p.exact for p in lane.pieces] == [True] * 3
    arc = lane.road.segments[1]
    assert arc.length == pytest.approx(150.0 * (1.0 - 1.75 * 0.01), rel=1e-14)
    xc, yc = road.center_of_curvature(100.0)
    s = np.linspace(lane.road.joins[0], lane.road.joins[1], 50)
    x, y = lane.road.position(s)
    np.testing.assert_allclose(np.hypot(x - xc, y - yc), 100.0 - 1.75, rtol=0, atol=1e-9)
    with pytest.warns(CurvatureDiscontinuityWarning, match="lane -1"):
        right = opendrive.read(path, lane_id=-1).road
    assert right.segments[1].curvature == pytest.approx(1.0 / (100.0 + 1.75), rel=1e-14)


@pytest.mark.parametrize("lane_id, width, offset", [(1, "3.5 0 0 0", None),
                                                    (2, "3.0 0.01 0 0", 0.5),
                                                    (-1, "3.5 0 0 0", -0.25)])
def test_lane_centre_lies_at_its_offset(tmp_path, lane_id, width, offset):
    # the toolbox's projection onto the reference line gives the lane's offset back
    ref = Road.from_preset("s-curve")
    path = ref.to_opendrive(tmp_path / "r.xodr")
    text = path.read_text().split("<lanes>")[0] + _lanes(width, offset) + "</road></OpenDRIVE>"
    path.write_text(text)
    # a widening lane bends where the reference line's curvature starts to change
    # (kappa_lane holds d' d kappa'): its curvature jumps there, and the road says so
    with (pytest.warns(CurvatureDiscontinuityWarning) if lane_id == 2 else
          contextlib.nullcontext()):
        imp = opendrive.read(path, lane_id=lane_id)
    lane = imp.road
    s = np.linspace(0.0, lane.length, 400)
    x, y = lane.position(s)
    proj = ref.project(x, y, s_guess=np.interp(s, [0, lane.length], [0, ref.length]),
                       window=60.0)
    w1, b1 = (float(v) for v in width.split()[:2])
    off = offset or 0.0
    d = {1: off + 0.5 * w1 + b1 * proj.s, 2: off + w1 + b1 * proj.s + 1.5,
         -1: off - 1.75}[lane_id]
    # within the lane's aim (1e-6 m), a few pieces' worth along the road
    assert np.max(np.abs(proj.lateral_offset - d)) < 5 * opendrive.LANE_TOLERANCE
    assert imp.max_error < 5 * opendrive.LANE_TOLERANCE
    if lane_id == -1:  # constant offset: kappa_lane = kappa / (1 - d kappa)
        k = ref.curvature(proj.s)
        np.testing.assert_allclose(lane.curvature(s), k / (1.0 - d * k), rtol=0, atol=2e-7)


def test_offset_beyond_the_radius_is_refused(tmp_path):
    path = Road([Arc(2.0, 0.5)]).to_opendrive(tmp_path / "r.xodr", lane_width=5.0)
    with pytest.raises(RoadDefinitionError, match=r"lane_id 1 lies at d = 2\.5 m .* beyond "
                                                  r"its radius 1/kappa = 2 m"):
        opendrive.read(path, lane_id=1)
    assert opendrive.read(path, lane_id=-1).road.segments[0].curvature == pytest.approx(0.5 / 2.25)


def test_s_range_cuts_the_road(tmp_path):
    road = roads.chapter_road_1()
    path = road.to_opendrive(tmp_path / "r.xodr")
    cut = roads.from_opendrive(path, s_range=(100.0, 500.0))
    assert cut.length == pytest.approx(400.0, abs=1e-12)
    s = np.linspace(0.0, 400.0, 101)
    np.testing.assert_allclose(np.array(cut.position(s)), np.array(road.position(s + 100.0)),
                               rtol=0, atol=1e-9)
    np.testing.assert_allclose(cut.curvature(s[:-1]), road.curvature(s[:-1] + 100.0), atol=1e-15)
    with pytest.raises(RoadDefinitionError, match=r"s_range must satisfy 0 <= s_start < s_end "
                                                  r"<= 800 m .* got 300.0, 200.0"):
        roads.from_opendrive(path, s_range=(300.0, 200.0))


def _poly_truth(cu, cv, p_end, hdg, x0, y0, n=7):
    """Points, arc lengths and curvatures of a parametric cubic (quad, polyval)."""
    P = np.polynomial.polynomial
    du, dv, ddu, ddv = P.polyder(cu), P.polyder(cv), P.polyder(cu, 2), P.polyder(cv, 2)
    ps = np.linspace(0.0, p_end, n)
    arc = np.array([quad(lambda q: math.hypot(P.polyval(q, du), P.polyval(q, dv)), 0.0, p,
                         epsabs=1e-13, epsrel=1e-13, limit=200)[0] for p in ps])
    u, v = P.polyval(ps, cu), P.polyval(ps, cv)
    x = x0 + math.cos(hdg) * u - math.sin(hdg) * v
    y = y0 + math.sin(hdg) * u + math.cos(hdg) * v
    a, b = P.polyval(ps, du), P.polyval(ps, dv)
    k = (a * P.polyval(ps, ddv) - b * P.polyval(ps, ddu)) / np.hypot(a, b) ** 3
    return arc, x, y, k


@pytest.mark.parametrize("p_range", ["arcLength", "normalized"])
def test_param_poly3_against_its_polynomial(tmp_path, p_range):
    length = 40.0
    cu = np.array([0.0, 1.0, 0.0, -2e-5])
    cv = np.array([0.0, 0.0, 4e-3, -5e-5])
    scale = length if p_range == "normalized" else 1.0
    p_end = 1.0 if p_range == "normalized" else length
    cu_f, cv_f = cu * scale ** np.arange(4), cv * scale ** np.arange(4)
    attrs = " ".join(f'{k}U="{float(a)!r}" {k}V="{float(b)!r}"'
                     for k, a, b in zip("abcd", cu_f, cv_f, strict=True))
    path = _file(tmp_path, f'<geometry s="0" x="3" y="-2" hdg="0.4" length="{length}">'
                           f'<paramPoly3 {attrs} pRange="{p_range}"/></geometry>')
    imp = opendrive.read(path)
    arc, x, y, k = _poly_truth(cu_f, cv_f, p_end, 0.4, 3.0, -2.0)
    assert imp.road.length == pytest.approx(arc[-1], abs=1e-9)
    ex, ey = imp.road.position(arc)
    assert np.max(np.hypot(ex - x, ey - y)) < 1e-6
    assert imp.max_error < 1e-6 and not imp.pieces[0].exact
    # the chain's curvature is linear between nodes near the polynomial's: O(h^2)
    np.testing.assert_allclose(imp.road.curvature(arc[:-1]), k[:-1], rtol=0, atol=1e-6)


def test_poly3_against_its_polynomial(tmp_path):
    cv = np.array([0.0, 0.0, 2e-3, -2e-5])
    arc_end = quad(lambda u: math.hypot(1.0, cv[1] + 2 * cv[2] * u + 3 * cv[3] * u * u),
                   0.0, 30.0, epsabs=1e-13, epsrel=1e-13, limit=200)[0]
    path = _file(tmp_path, f'<geometry s="0" x="0" y="0" hdg="0" length="{arc_end!r}"><poly3 '
                           f'a="0" b="0" c="{float(cv[2])!r}" d="{float(cv[3])!r}"/></geometry>')
    imp = opendrive.read(path)
    arc, x, y, _ = _poly_truth(np.array([0.0, 1.0, 0, 0]), cv, 30.0, 0.0, 0.0, 0.0)
    ex, ey = imp.road.position(arc)
    assert np.max(np.hypot(ex - x, ey - y)) < 1e-6


def _sg_write(path, geoms):
    from scenariogeneration import xodr

    road = xodr.create_road(geoms, id=1, left_lanes=1, right_lanes=1, lane_width=3.5)
    odr = xodr.OpenDrive("peer")
    odr.add_road(road)
    odr.adjust_roads_and_lanes()
    odr.write_xml(str(path))
    return road


# the peer's import (0.33 CPU-s) once per run: its tests on one worker (test_bank.py's too)
@pytest.mark.xdist_group("scenariogeneration")
def test_file_written_by_scenariogeneration(tmp_path):
    import pyclothoids
    from scenariogeneration import xodr

    path = tmp_path / "sg.xodr"
    _sg_write(path, [xodr.Line(50), xodr.Spiral(0.0, 0.02, 40), xodr.Arc(0.02, 60),
                     xodr.Spiral(0.02, 0.0, 30), xodr.Line(50)])
    imp = opendrive.read(path)
    assert [p.kind for p in imp.pieces] == ["line", "spiral", "arc", "spiral", "line"]
    assert imp.road.segments[1:4] == (Clothoid(40.0, 0.0, 0.02), Arc(60.0, 0.02),
                                      Clothoid(30.0, 0.02, 0.0))
    # the peer's own clothoid evaluation (pyclothoids), from the poses the peer wrote
    import xml.etree.ElementTree as ET

    for g in ET.parse(path).getroot().iter("geometry"):
        spiral = g.find("spiral")
        if spiral is None:
            continue
        s0, x0, y0, h0, ln = (float(g.get(k)) for k in ("s", "x", "y", "hdg", "length"))
        k0, k1 = float(spiral.get("curvStart")), float(spiral.get("curvEnd"))
        peer = pyclothoids.Clothoid.StandardParams(x0, y0, h0, k0, (k1 - k0) / ln, ln)
        u = np.linspace(0.0, ln, 9)
        px, py = np.array([peer.X(v) for v in u]), np.array([peer.Y(v) for v in u])
        ex, ey = imp.road.position(s0 + u)
        assert np.max(np.hypot(ex - px, ey - py)) < 1e-6
        pk = np.array([peer.ThetaD(v) for v in u])
        assert np.max(np.abs(imp.road.curvature(s0 + u[:-1]) - pk[:-1])) < 1e-9


@pytest.mark.xdist_group("scenariogeneration")
def test_param_poly3_written_by_scenariogeneration(tmp_path):
    from scenariogeneration import xodr

    path = tmp_path / "sg2.xodr"
    peer = _sg_write(path, [xodr.Line(20), xodr.ParamPoly3(0, 30, 0, -2, 0, 0, 6, -2,
                                                             prange="normalized"),
                            xodr.Line(20)])
    with pytest.warns(CurvatureDiscontinuityWarning):  # the polynomial starts curved
        imp = opendrive.read(path)
    assert [p.kind for p in imp.pieces] == ["line", "paramPoly3", "line"]
    # the peer's arc length of the polynomial and the pose where it says it ends
    poly = peer.planview._raw_geometries[1]
    line = peer.planview._raw_geometries[2]
    assert imp.road.segments[-1] == Line(20.0)
    assert imp.road.length - 40.0 == pytest.approx(poly.length, abs=1e-6)
    end = imp.road.joins[-1]
    x, y = imp.road.position(end)
    import xml.etree.ElementTree as ET

    g3 = ET.parse(path).getroot().findall("road/planView/geometry")[2]
    assert math.hypot(x - float(g3.get("x")), y - float(g3.get("y"))) < 1e-6
    # within the chain's aim: APPROXIMATION_TOLERANCE / (the 20 m that follow)
    assert imp.road.heading(end) == pytest.approx(float(g3.get("hdg")), abs=1e-7 / 20.0)
    assert line.length == 20
    # and pyxodr's sampled polyline of the same file lies on the imported road
    from pyxodr.road_objects.network import RoadNetwork

    (other,) = RoadNetwork(str(path), resolution=0.5).get_roads()
    ref = other.reference_line
    proj = imp.road.project(ref[:, 0], ref[:, 1])
    assert np.max(np.abs(proj.lateral_offset)) < 0.01
    assert proj.s[-1] == pytest.approx(imp.road.length, abs=0.01)


def test_pyxodr_reads_the_exported_roads(tmp_path):
    from pyxodr.road_objects.network import RoadNetwork

    for road in _designer_roads():
        path = road.to_opendrive(tmp_path / f"{road.name}.xodr")
        (peer,) = RoadNetwork(str(path), resolution=1.0).get_roads()
        ref = peer.reference_line
        s_guess = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(ref, axis=0).T))))
        proj = road.project(ref[:, 0], ref[:, 1], s_guess=s_guess, window=20.0)
        assert np.max(np.abs(proj.lateral_offset)) < 0.01
        assert proj.s[-1] == pytest.approx(road.length, abs=0.01)


# -- bad input ----------------------------------------------------------------------
def test_bad_files_are_refused_with_one_line(tmp_path, monkeypatch):
    line = '<geometry s="0" x="0" y="0" hdg="0" length="10"><line/></geometry>'
    cases = [
        ("<OpenDRIVE><road", r"is not XML: .*\(line 1, column"),
        ("<road/>", r"is not OpenDRIVE: its root element is <road>, expected <OpenDRIVE>"),
        ('<?xml version="1.0"?><!DOCTYPE lolz [<!ENTITY lol "lol"><!ENTITY lol2 '
         '"&lol;&lol;&lol;">]><OpenDRIVE>&lol2;</OpenDRIVE>', r"declares a DTD"),
    ]
    for i, (text, match) in enumerate(cases):
        p = tmp_path / f"bad{i}.xodr"
        p.write_text(text)
        with pytest.raises(RoadDefinitionError, match=match) as info:
            opendrive.read(p)
        assert "\n" not in str(info.value)
    p = _file(tmp_path, '<geometry s="0" x="0" y="0" hdg="0" length="10"><spline/></geometry>')
    with pytest.raises(RoadDefinitionError, match=r"geometry\[0\]: unsupported geometry "
                                                  r"<spline> at s = 0 m; a <geometry> holds"):
        opendrive.read(p)
    p = _file(tmp_path, '<geometry s="0" x="0" y="0" hdg="0" length="ten"><line/></geometry>')
    with pytest.raises(RoadDefinitionError, match=r"<geometry> attribute length must be a "
                                                  r"finite number \[m\], got 'ten'"):
        opendrive.read(p)
    p = _file(tmp_path, line + '<geometry s="10" x="10.01" y="0" hdg="0" length="5"><line/>'
                               "</geometry>")
    with pytest.raises(RoadDefinitionError, match=r"position gap of 0.01 m between geometry\[0\]"
                                                  r" \(<line>, s = 0 m\) and geometry\[1\]"):
        opendrive.read(p)
    assert opendrive.read(p, allow_gaps=True).max_error == pytest.approx(0.01, rel=1e-6)
    with pytest.raises(RoadDefinitionError, match=r"road_id must be one of \['7'\]"):
        opendrive.read(p, road_id=3)
    two = tmp_path / "two.xodr"
    two.write_text(p.read_text().replace("</road>", '</road><road id="8"><planView>'
                                         f"{line}</planView></road>"))
    with pytest.raises(RoadDefinitionError, match=r"road_id must name one of the 2 roads .* "
                                                  r"\(ids \['7', '8'\]\), got None"):
        opendrive.read(two)
    assert opendrive.read(two, road_id="8").road_id == "8"
    p = _file(tmp_path, line, lanes=_lanes())
    with pytest.raises(RoadDefinitionError, match=r"lane_id must be a lane of every <lane"
                                                  r"Section> .* got -2; .* right lanes \[-1\]"):
        opendrive.read(p, lane_id=-2)
    p = _file(tmp_path, '<geometry s="0" x="0" y="0" hdg="0" length="10"><paramPoly3 aU="0" '
                        'bU="0" cU="1" dU="0" aV="0" bV="0" cV="0" dV="1" pRange="normalized"/>'
                        "</geometry>")
    with pytest.raises(RoadDefinitionError, match=r"<paramPoly3>: the curve has no tangent "
                                                  r"somewhere in s = 0 \.\. 10 m \(a cusp"):
        opendrive.read(p)
    p = _file(tmp_path, '<geometry s="0" x="0" y="0" hdg="0" length="1"><arc curvature="5e3"/>'
                        "</geometry>")
    with pytest.raises(RoadDefinitionError, match=r"geometry\[0\] <arc> at s = 0 \.\. 1 m: Arc: "
                                                  r"curvature must be between -1000 and 1000"):
        opendrive.read(p)
    monkeypatch.setattr(errors, "MAX_FILE_BYTES", 100)
    with pytest.raises(RoadDefinitionError, match=r"above the limit 100 of an OpenDRIVE file"):
        opendrive.read(p)


# -- CLI ------------------------------------------------------------------------------
def _cli(capsys, *argv):
    from lazyveh_ctrl import cli

    rc = cli.main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_cli_export_check_and_follow(tmp_path, capsys):
    import json

    path = tmp_path / "lc.xodr"
    rc, out, _ = _cli(capsys, "road", "export", "lane-change", "--to", str(path),
                      "--lane-width", "3.25")
    assert rc == 0 and "5 geometries" in out
    assert roads.from_opendrive(path).segments == Road.from_preset("lane-change").segments
    rc, out, _ = _cli(capsys, "road", "check", str(path), "--vx", "15", "--lane", "-1")
    assert rc == 0
    lines = [ln.split() for ln in out.splitlines() if "geometry[" in ln]
    assert [(w[0], w[1], w[4]) for w in lines] == [
        ("geometry[0]", "<line>", "0"), ("geometry[1]", "<spiral>", "30"),
        ("geometry[2]", "<spiral>", "40"), ("geometry[3]", "<spiral>", "60"),
        ("geometry[4]", "<line>", "70")]
    # the path-following study runs unchanged: the same numbers as on the preset
    runs = []
    for road in ("lane-change", str(path)):
        rc, out, _ = _cli(capsys, "follow", "--road", road, "--vx", "15", "--law", "inverse",
                          "--feedback", "lqr", "--format", "json")
        assert rc == 0
        runs.append(json.loads(out))
    assert runs[0] == runs[1]
    rc, out, _ = _cli(capsys, "follow", "--road", str(path), "--lane", "1", "--s-range", "10",
                      "120", "--vx", "15", "--law", "inverse", "--feedback", "lqr",
                      "--format", "json")
    assert rc == 0 and json.loads(out)["max_cross_track_error"] < 0.05


def test_cli_bad_opendrive_input_is_one_line_exit_2(tmp_path, capsys):
    path = roads.chapter_road_1().to_opendrive(tmp_path / "r.xodr")
    for argv, match in [
        (["--road-id", "9"], r"--road-id must be one of \['1'\]"),
        (["--lane", "-3"], r"--lane must be a lane of every <laneSection>"),
        (["--s-range", "5", "900"], r"--s-range must satisfy 0 <= s_start < s_end <= 800 m"),
    ]:
        rc, out, err = _cli(capsys, "road", "check", str(path), "--vx", "15", *argv)
        assert rc == 2 and out == "" and err.count("\n") == 1
        assert re.search(match, err), err
    rc, _, err = _cli(capsys, "road", "check", "s-curve", "--vx", "15", "--lane", "1")
    assert rc == 2 and "--lane applies to an OpenDRIVE road" in err
    rc, _, err = _cli(capsys, "road", "export", "s-curve", "--to", str(tmp_path / "x.toml"))
    assert rc == 2 and "--to must be an .xodr file" in err


def _border_lanes(offset="0.3 0.002 0 0"):
    """Lanes 1, 2 and -1 by their outer borders (t from the reference line, left positive)."""
    lo = "".join(f'{k}="{v}" ' for k, v in zip("abcd", offset.split(), strict=True))
    return (f'<lanes><laneOffset s="0" {lo}/><laneSection s="0"><left>'
            '<lane id="2" type="driving"><border sOffset="0" a="6.8" b="0.004" c="0" d="0"/>'
            '</lane><lane id="1" type="driving"><border sOffset="0" a="3.8" b="0.002" c="0" '
            'd="0"/></lane></left><center><lane id="0" type="none"/></center><right>'
            '<lane id="-1" type="driving"><border sOffset="0" a="-3.2" b="0.002" c="1e-6" '
            'd="0"/></lane></right></laneSection></lanes>')


def _width_lanes(offset="0.3 0.002 0 0"):
    """The same lanes by their widths: the distance between a lane's edges."""
    lo = "".join(f'{k}="{v}" ' for k, v in zip("abcd", offset.split(), strict=True))
    return (f'<lanes><laneOffset s="0" {lo}/><laneSection s="0"><left>'
            '<lane id="2" type="driving"><width sOffset="0" a="3.0" b="0.002" c="0" d="0"/>'
            '</lane><lane id="1" type="driving"><width sOffset="0" a="3.5" b="0" c="0" '
            'd="0"/></lane></left><center><lane id="0" type="none"/></center><right>'
            '<lane id="-1" type="driving"><width sOffset="0" a="3.5" b="0" c="-1e-6" d="0"/>'
            '</lane></right></laneSection></lanes>')


# the sloped offset meets the spiral's curvature rate at the join: both lanes warn alike
@pytest.mark.filterwarnings("ignore::lazyveh_ctrl.errors.CurvatureDiscontinuityWarning")
@pytest.mark.parametrize("lane_id", [1, 2, -1])
def test_border_lanes_are_the_lanes_their_widths_describe(tmp_path, lane_id):
    """A lane given by its outer <border> is the lane whose <width> spans its two edges."""
    body = ('<geometry s="0" x="0" y="0" hdg="0.2" length="40"><line/></geometry>'
            '<geometry s="40" x="39.20266311" y="7.94677323" hdg="0.2" length="30">'
            '<spiral curvStart="0" curvEnd="0.01"/></geometry>')
    by_border = opendrive.read(_file(tmp_path, body, "b.xodr", _border_lanes()), lane_id=lane_id)
    by_width = opendrive.read(_file(tmp_path, body, "w.xodr", _width_lanes()), lane_id=lane_id)
    s = np.linspace(0.0, by_width.road.length, 41)
    assert by_border.road.length == pytest.approx(by_width.road.length, rel=1e-12)
    for a, b in zip(by_border.road.evaluate(s)[1:], by_width.road.evaluate(s)[1:], strict=True):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-9)


# -- long roads: the lane's pieces refined in one batch (opendrive._drive) ------------------
def _long_road_file(tmp_path, n=4):
    """Lines, spirals, arcs, a paramPoly3 in each block; a lane whose width varies."""
    body, s, x, y, h = [], 0.0, 0.0, 0.0, 0.0
    for i in range(n):
        k = 0.01 if i % 2 else -0.012
        road = Road((Line(8.0), Clothoid(12.0, 0.0, k), Arc(10.0, k), Clothoid(12.0, k, 0.0)),
                    Start(x, y, h))
        for seg, p in zip(road.segments, road.pieces.s0, strict=True):
            px, py = road.position(p)
            hd = float(road.heading(p))
            kind = ("<line/>" if isinstance(seg, Line) else
                    f'<arc curvature="{seg.curvature!r}"/>' if isinstance(seg, Arc) else
                    f'<spiral curvStart="{seg.curvature_start!r}" '
                    f'curvEnd="{seg.curvature_end!r}"/>')
            body.append(f'<geometry s="{s + float(p)!r}" x="{float(px)!r}" y="{float(py)!r}" '
                        f'hdg="{hd!r}" length="{seg.length!r}">{kind}</geometry>')
        s += road.length
        x, y = (float(v) for v in road.position(road.length))
        h = float(road.heading(road.length))
        # a paramPoly3 on the tangent: u = t, v = c t^2 over 10 m of u (normalized)
        c = 1e-3
        body.append(f'<geometry s="{s!r}" x="{x!r}" y="{y!r}" hdg="{h!r}" length="{{L{i}}}">'
                    f'<paramPoly3 aU="0" bU="10.0" cU="0" dU="0" aV="0" bV="0" cV="{c * 100!r}" '
                    'dV="0" pRange="normalized"/></geometry>')
        q = 2 * c * 10.0  # the arc length of (t, c t^2), closed form
        arc = (q * math.hypot(1.0, q) + math.asinh(q)) / (4 * c)
        body[-1] = body[-1].replace(f"{{L{i}}}", repr(arc))
        x += math.cos(h) * 10.0 - math.sin(h) * c * 100
        y += math.sin(h) * 10.0 + math.cos(h) * c * 100
        h += math.atan(2 * c * 10.0)
        s += arc
    lanes = ('<lanes><laneSection s="0"><left><lane id="1" type="driving"><width sOffset="0" '
             'a="3.5" b="0" c="0" d="0"/></lane></left><center><lane id="0" type="none"/>'
             '</center><right><lane id="-1" type="driving"><width sOffset="0" a="3.5" '
             'b="1e-3" c="-1e-6" d="0"/></lane></right></laneSection></lanes>')
    return _file(tmp_path, "".join(body), "long.xodr", lanes)


# the parabolas start with a curvature 2 c after the lines: the joins warn
@pytest.mark.filterwarnings("ignore::lazyveh_ctrl.errors.CurvatureDiscontinuityWarning")
@pytest.mark.parametrize("lane_id", [None, -1])
def test_a_long_roads_lane_batched_is_the_lane_piece_by_piece(tmp_path, monkeypatch, lane_id):
    """Every piece's refinement in one batch gives the pieces one at a time gives, bit for bit."""
    path = _long_road_file(tmp_path)
    batched = opendrive.read(path, lane_id=lane_id)

    def one_at_a_time(tasks, lanes, drive=opendrive._drive):
        return [drive([task], lanes)[0] for task in tasks]

    monkeypatch.setattr(opendrive, "_drive", one_at_a_time)
    alone = opendrive.read(path, lane_id=lane_id)
    assert batched.road.segments == alone.road.segments and batched.road.start == alone.road.start
    assert batched.pieces == alone.pieces and batched.road.bank == alone.road.bank
    s = np.linspace(0.0, alone.road.length, 401)
    for a, b in zip(batched.road.evaluate(s), alone.road.evaluate(s), strict=True):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
    kinds = {p.kind for p in batched.pieces}
    assert kinds == {"line", "arc", "spiral", "paramPoly3"}
    assert lane_id is None or not all(p.exact for p in batched.pieces)


def test_chain_is_the_pieces_added_one_at_a_time():
    """geometry.chain(s) (one batch of deltas, running sums) against piece by piece, bit for bit.

    And geometry.evaluate_chains on several chains against evaluate on each, bit for bit.
    """
    from lazyveh_ctrl.core import geometry

    rng = np.random.default_rng(24)
    n = 60
    length = rng.uniform(0.01, 200.0, n)
    k0 = rng.uniform(-0.05, 0.05, n)
    k1 = np.where(rng.random(n) < 0.3, k0, rng.uniform(-0.05, 0.05, n))
    k1[::7] = k0[::7] + 1e-10  # nearly arcs: the quadrature path, its panels piece by piece
    got = geometry.chain(length, k0, k1, 3.0, -1.0, 0.7)
    x, y, th = 3.0, -1.0, 0.7
    for i in range(n):
        assert (got.x0[i], got.y0[i], got.theta0[i]) == (x, y, th)
        rate = 0.0 if k1[i] == k0[i] else (k1[i] - k0[i]) / length[i]
        dx, dy = geometry.piece_delta(th, k0[i], rate, length[i], length[i])
        x, y = x + float(dx), y + float(dy)
        th = th + length[i] * 0.5 * (k0[i] + k1[i])
    assert got.length.size == n and geometry.chain([], [], []).length.size == 0
    # several chains at once (the lane import's batch), and their points: each as alone
    items = [(length[a:b], k0[a:b], k1[a:b], 1.0 * a, -2.0, 0.1 * a)
             for a, b in ((0, 25), (25, 26), (26, 60))]
    many = geometry.chains(items)
    s_each = [np.linspace(-5.0, p.s0[-1] + p.length[-1] + 5.0, 301) for p in many]
    points = geometry.evaluate_chains(many, s_each)
    for item, p, q, (x, y) in zip(items, many, s_each, points, strict=True):
        alone = geometry.chain(*item)
        for a, b in zip(p, alone, strict=True):
            np.testing.assert_array_equal(a, b)
        ex, ey, _, _ = geometry.evaluate(alone, q)
        np.testing.assert_array_equal(x, ex)
        np.testing.assert_array_equal(y, ey)
