"""Adversarial input at the CLI, and ``reproduce`` writing safely (issue 10, parts 1, 4, 5).

Every bad input is a case: the arguments (and the files they name, written to
``tmp_path``), the exit status, exactly one line on stderr and the words that
line must hold. Each case runs in-process under ``np.errstate`` that raises on
overflow, division by zero and invalid operations, and with RuntimeWarning an
error, so a numpy warning that would reach the user fails its case.

The ``reproduce`` tests run one quick report (module scope), then start other
runs into its folder and kill them (SIGKILL, SIGINT) or meet their lock; the
rest of the writing rules run on stub studies, in well under a second each.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import queue
import re
import shutil
import signal
import stat
import subprocess
import sys
import tempfile
import threading
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

from lazyveh_ctrl import cli
from lazyveh_ctrl.cli import main
from lazyveh_ctrl.report import figures, numbers, run, studies, table


def _vehicle_toml(name: str = "test car", **fields) -> str:
    values = {"mass": 1000.0, "a1": 1.0, "a2": 1.5, "yaw_inertia": 1650.0,
              "cornering_stiffness_front": 60000.0, "cornering_stiffness_rear": 60000.0}
    values.update(fields)
    return (f"[vehicle]\nname = {json.dumps(name, ensure_ascii=False)}\n"
            + "".join(f"{k} = {v!r}\n" for k, v in values.items()))


def _zigzag_road(n: int) -> str:
    """``n`` arcs of 1 m, curvature alternating +-0.001 1/m: ``n - 1`` curvature jumps."""
    parts = ['name = "zigzag"']
    for i in range(n):
        parts.append(f'[[segments]]\ntype = "arc"\nlength = 1.0\n'
                     f"curvature = {0.001 if i % 2 else -0.001}")
    return "\n".join(parts) + "\n"


LATIN1_VEHICLE = _vehicle_toml("café").encode("latin-1")
LATIN1_ROAD = 'name = "route à côté"\n[[segments]]\ntype = "line"\nlength = 50.0\n'.encode(
    "latin-1")
ZIGZAG = _zigzag_road(10_000)
NOT_TOML = "this is not = = TOML\n"
MANEUVER = ('[maneuver]\nname = "my-ramp"\ntime = [0.0, 1.0, 4.0]\nv_x = [20.0, 20.0, 25.0]\n'
            'delta = [0.0, 0.02, 0.02]\n')

# (argv, files written to tmp_path, words the one stderr line must hold). Every
# case exits 2. "{tmp}" in an argument is tmp_path.
BAD_INPUT = [
    # negative numbers are numbers, refused as speeds by the library's check
    pytest.param(["steady-state", "--vx", "-inf"], {}, ["--vx", "-inf", "0.001", "1000 m/s"],
                 id="steady-state --vx -inf"),
    pytest.param(["steady-state", "--vx", "10", "-1e3"], {}, ["--vx", "-1000"],
                 id="steady-state --vx 10 -1e3"),
    pytest.param(["follow", "--road", "chapter-road-2", "--vx", "-inf"], {}, ["--vx", "-inf"],
                 id="follow --vx -inf"),
    pytest.param(["road", "check", "chapter-road-2", "--vx", "-.5"], {}, ["--vx", "-0.5"],
                 id="road check --vx -.5"),
    pytest.param(["steady-state", "--vx", "1e400"], {}, ["--vx", "inf"], id="--vx 1e400"),
    pytest.param(["steady-state", "--vx", "1e-320"], {}, ["--vx", "1e-320"], id="--vx 1e-320"),
    # numbers: what float() reads, except underscores; the flag is named
    pytest.param(["steady-state", "--vx", "1_0"], {}, ["argument --vx", "underscores", "'1_0'"],
                 id="--vx 1_0"),
    pytest.param(["icr", "--x0", "0.5", "--y0", "6_0"], {}, ["argument --y0", "underscores"],
                 id="--y0 6_0"),
    pytest.param(["icr", "--x0", "0.5", "--y0", "60", "--ay-max", "0x5"], {},
                 ["argument --ay-max", "expected a number", "'0x5'"], id="--ay-max 0x5"),
    pytest.param(["follow", "--road", "chapter-road-2", "--vx", ""], {},
                 ["argument --vx", "expected a number", "''"], id="follow --vx ''"),
    # the library's argument names become the CLI's flags
    pytest.param(["icr", "--x0", "0.5", "--y0", "60", "--vx-range", "5", "1"], {},
                 ["--vx-range must be", "(5.0, 1.0)"], id="icr --vx-range 5 1"),
    pytest.param(["icr", "--x0", "0.5", "--y0", "60", "--ay-max", "-1"], {},
                 ["argument --ay-max", "must be finite and > 0 m/s^2", "-1"],
                 id="icr --ay-max -1"),
    # an empty string is refused, never a silent default
    pytest.param(["steady-state", "--vehicle", ""], {}, ["argument --vehicle", "empty"],
                 id="--vehicle ''"),
    pytest.param(["steady-state", "--preset", ""], {}, ["argument --preset", "empty"],
                 id="--preset ''"),
    pytest.param(["follow", "--road", "chapter-road-2", "--vx", "22", "--plant-vehicle", ""],
                 {}, ["argument --plant-vehicle", "empty"], id="--plant-vehicle ''"),
    pytest.param(["maneuver", "--name", "chapter-steer-ramp", "--plot", ""], {},
                 ["argument --plot", "empty"], id="--plot ''"),
    pytest.param(["reproduce", "--out", ""], {}, ["argument --out", "empty"], id="--out ''"),
    pytest.param(["follow", "--road", "", "--vx", "22"], {}, ["argument --road", "empty"],
                 id="--road ''"),
    pytest.param(["road", "check", " ", "--vx", "22"], {}, ["argument FILE", "empty"],
                 id="road check ' '"),
    pytest.param(["reproduction-docs", ""], {}, ["argument DOCS", "empty"],
                 id="reproduction-docs ''"),
    # --plot: a format matplotlib writes, in a folder that exists
    pytest.param(["maneuver", "--name", "chapter-steer-ramp", "--plot", "{tmp}/x.foo"], {},
                 ["argument --plot", "'.foo'", ".png", ".pdf", ".svg"], id="--plot x.foo"),
    pytest.param(["follow", "--road", "chapter-road-2", "--vx", "22", "--plot",
                  "{tmp}/x.toml"], {}, ["argument --plot", "'.toml'", ".png"],
                 id="--plot x.toml"),
    pytest.param(["maneuver", "--name", "chapter-steer-ramp", "--plot", "{tmp}/figure"], {},
                 ["argument --plot", "no suffix"], id="--plot without suffix"),
    pytest.param(["maneuver", "--name", "chapter-steer-ramp", "--plot",
                  "{tmp}/missing/x.png"], {}, ["argument --plot", "does not exist"],
                 id="--plot in a missing folder"),
    pytest.param(["maneuver", "--name", "chapter-steer-ramp", "--plot", "{tmp}/d.png"],
                 {"d.png/keep": ""}, ["argument --plot", "is a folder"], id="--plot a folder"),
    # files that are not UTF-8, not TOML, not files, or out of range
    pytest.param(["steady-state", "--vehicle", "{tmp}/car.toml"], {"car.toml": LATIN1_VEHICLE},
                 ["car.toml", "UTF-8"], id="non-UTF-8 --vehicle"),
    pytest.param(["follow", "--road", "chapter-road-2", "--vx", "22", "--plant-vehicle",
                  "{tmp}/car.toml"], {"car.toml": LATIN1_VEHICLE}, ["car.toml", "UTF-8"],
                 id="non-UTF-8 --plant-vehicle"),
    pytest.param(["follow", "--road", "{tmp}/road.toml", "--vx", "22"],
                 {"road.toml": LATIN1_ROAD}, ["road.toml", "UTF-8"], id="non-UTF-8 --road"),
    pytest.param(["road", "check", "{tmp}/road.toml", "--vx", "22"], {"road.toml": LATIN1_ROAD},
                 ["road.toml", "UTF-8"], id="non-UTF-8 road check"),
    pytest.param(["steady-state", "--vehicle", "{tmp}/car.toml"], {"car.toml": NOT_TOML},
                 ["car.toml", "TOML"], id="--vehicle not TOML"),
    pytest.param(["steady-state", "--vehicle", "{tmp}"], {}, ["is not a regular file"],
                 id="--vehicle a folder"),
    pytest.param(["steady-state", "--vehicle", "/dev/zero"], {}, ["is not a regular file"],
                 id="--vehicle a device"),
    pytest.param(["steady-state", "--vehicle", "{tmp}/car.toml"],
                 {"car.toml": _vehicle_toml(cornering_stiffness_front=1e300)},
                 ["cornering_stiffness_front", "N/rad"], id="C1 = 1e300"),
    pytest.param(["steady-state", "--vehicle", "{tmp}/car.toml"],
                 {"car.toml": _vehicle_toml(mass=1e308)}, ["mass", "kg"], id="mass = 1e308"),
    pytest.param(["road", "check", "{tmp}/road", "--vx", "22"], {}, ["FILE must be a preset"],
                 id="road check not a .toml"),
    # the limits, in the CLI's units (degrees for the steer)
    pytest.param(["road", "check", "chapter-road-2", "--vx", "22", "--steer-max", "-1"], {},
                 ["argument --steer-max", "must be finite and > 0 deg", "-1"],
                 id="--steer-max -1"),
    pytest.param(["follow", "--road", "chapter-road-2", "--vx", "22", "--steer-rate-max", "0"],
                 {}, ["argument --steer-rate-max", "must be finite and > 0 deg/s"],
                 id="--steer-rate-max 0"),
    pytest.param(["road", "check", "chapter-road-2", "--vx", "22", "--ay-max", "nan"], {},
                 ["argument --ay-max", "must be finite and > 0 m/s^2", "nan"],
                 id="road check --ay-max nan"),
    pytest.param(["follow", "--road", "chapter-road-2", "--vx", "22", "--lane-half-width",
                  "-inf"], {}, ["argument --lane-half-width", "must be finite and > 0 m"],
                 id="--lane-half-width -inf"),
    # time series out: a file in a folder that exists, JSON for --series
    pytest.param(["maneuver", "--name", "chapter-steer-ramp", "--csv", "{tmp}/no/m.csv"], {},
                 ["argument --csv", "does not exist"], id="--csv in a missing folder"),
    pytest.param(["follow", "--road", "chapter-road-2", "--vx", "22", "--csv", "{tmp}"], {},
                 ["argument --csv", "is a folder"], id="--csv a folder"),
    pytest.param(["follow", "--road", "chapter-road-2", "--vx", "22", "--series"], {},
                 ["--series", "--format json"], id="--series without json"),
    # maneuver files: validated as Maneuver is, one line each
    pytest.param(["maneuver"], {}, ["one of the arguments --name --file is required"],
                 id="maneuver without --name or --file"),
    pytest.param(["maneuver", "--name", "chapter-steer-ramp", "--file", "{tmp}/m.toml"], {},
                 ["--file", "not allowed with argument --name"], id="--name and --file"),
    pytest.param(["maneuver", "--file", "{tmp}/m.toml"], {}, ["m.toml", "cannot be read"],
                 id="--file missing"),
    pytest.param(["maneuver", "--file", "{tmp}"], {}, ["not a regular file"],
                 id="--file a folder"),
    pytest.param(["maneuver", "--file", "{tmp}/m.toml"], {"m.toml": NOT_TOML},
                 ["m.toml", "not valid TOML"], id="--file not TOML"),
    pytest.param(["maneuver", "--file", "{tmp}/m.toml"],
                 {"m.toml": b'[maneuver]\nname = "\xe9"\ntime = [0.0, 1.0]\n'},
                 ["m.toml", "UTF-8"], id="--file not UTF-8"),
    pytest.param(["maneuver", "--file", "{tmp}/m.toml"], {"m.toml": "time = [0, 1]\n"},
                 ["one [maneuver] table", "['time']"], id="--file without [maneuver]"),
    pytest.param(["maneuver", "--file", "{tmp}/m.toml"],
                 {"m.toml": MANEUVER.replace("delta", "steer")},
                 ["unknown keys ['steer']", "allowed: time, v_x, delta"],
                 id="--file unknown key"),
    pytest.param(["maneuver", "--file", "{tmp}/m.toml"],
                 {"m.toml": MANEUVER.replace("delta = [0.0, 0.02, 0.02]\n", "")},
                 ["missing delta", "[rad]"], id="--file without delta"),
    pytest.param(["maneuver", "--file", "{tmp}/m.toml"],
                 {"m.toml": MANEUVER.replace("[20.0, 20.0, 25.0]", "[20.0, 0.0, 25.0]")},
                 ["[maneuver] v_x must be finite, between 0.001 and 1000 m/s",
                  "got 0.0 at t = 1.0 s"],
                 id="--file v_x 0"),
    pytest.param(["maneuver", "--file", "{tmp}/m.toml"],
                 {"m.toml": MANEUVER.replace("[0.0, 1.0, 4.0]", "[0.0, 4.0, 1.0]")},
                 ["[maneuver] time must be strictly increasing"], id="--file time backwards"),
    pytest.param(["maneuver", "--file", "{tmp}/m.toml"],
                 {"m.toml": MANEUVER.replace("[0.0, 0.02, 0.02]", "[0.0, 0.02]")},
                 ["same length", "3, 3, 2"], id="--file lengths differ"),
    pytest.param(["maneuver", "--file", "{tmp}/m.toml"],
                 {"m.toml": MANEUVER.replace("[0.0, 0.02, 0.02]", "[0.0, true, 0.02]")},
                 ["[maneuver] delta: expected an array of numbers in rad"],
                 id="--file a boolean"),
    pytest.param(["maneuver", "--file", "{tmp}/m.toml"],
                 {"m.toml": MANEUVER.replace("[0.0, 0.02, 0.02]", "[0.0, nan, 0.02]")},
                 ["[maneuver] delta must be finite rad", "nan"], id="--file nan"),
    pytest.param(["maneuver", "--file", "{tmp}/m.toml"],
                 {"m.toml": MANEUVER + "x0 = [0.0, 0.0, 0.0, 0.0]\n"},
                 ["[maneuver] x0: expected 5 numbers", "v_y [m/s]", "got 4"], id="--file x0 4"),
    pytest.param(["maneuver", "--file", "{tmp}/m.toml"],
                 {"m.toml": MANEUVER + "x0 = [inf, 0.0, 0.0, 0.0, 0.0]\n"},
                 ["x0 (the initial state) must be 5 finite values"], id="--file x0 inf"),
    pytest.param(["maneuver", "--file", "{tmp}/m.toml"],
                 {"m.toml": MANEUVER.replace('"my-ramp"', "3")},
                 ["[maneuver] name: expected a string"], id="--file name not a string"),
    pytest.param(["maneuver", "--file", "{tmp}/m.toml"],
                 {"m.toml": MANEUVER.replace("4.0]", "4.0e9]")},
                 ["[maneuver] time", "1e+06 s", "4000000000.0 s", "near 0"],
                 id="--file of 4e9 s"),
    pytest.param(["maneuver", "--file", "{tmp}/m.toml"],
                 {"m.toml": MANEUVER.replace("4.0]", "4.0e5]")},
                 ["samples", "above the limit", "--dt"], id="--file of 4e5 s"),
    # --out: a file, under a file (read-only folders: test_out_read_only)
    pytest.param(["reproduce", "--out", "{tmp}/afile"], {"afile": "x"},
                 ["'", "afile", "is a file"], id="--out a file"),
    pytest.param(["reproduce", "--out", "{tmp}/afile/report"], {"afile": "x"},
                 ["afile/report", "under a file"], id="--out under a file"),
    pytest.param(["reproduce", "--out", "{tmp}/out"], {"out/numbers.json/x": ""},
                 ["numbers.json", "folder"], id="--out holding a folder numbers.json"),
    pytest.param(["frobnicate"], {}, ["invalid choice", "'frobnicate'"], id="unknown command"),
]
# Completed checks that say "not feasible": exit 3, one line on stderr, nothing on stdout.
NOT_FEASIBLE = [
    # a road of 10,000 joins: one line, the 9,999 jumps summarised
    pytest.param(["follow", "--road", "{tmp}/zig.toml", "--vx", "10"], {"zig.toml": ZIGZAG},
                 ["not feasible", "9,999 joins with curvature jumps; first at s = 1 m",
                  "--no-check"], id="follow a road of 10,000 joins"),
    pytest.param(["follow", "--road", "chapter-road-1", "--vx", "20"], {},
                 ["nominal road check", "--ay-max 4.905 m/s^2", "(segment 2)"],
                 id="follow chapter-road-1 at 20 m/s"),
    pytest.param(["follow", "--road", "chapter-road-2", "--vx", "22", "--steer-max", "2"], {},
                 ["exceeds --steer-max 2 deg"], id="follow --steer-max 2"),
]
# Internal names a message must not show (the user gave flags and files).
INTERNAL = ("Traceback", "timepts", "x0 must", "index (", "np.float64", "v_x_range",
            "a_y_max must")


def _write_files(tmp_path: Path, files: dict) -> None:
    for name, body in files.items():
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(body, bytes):
            path.write_bytes(body)
        else:
            path.write_text(body, encoding="utf-8")


def _run_cli(capsys, argv, tmp_path):
    """``main(argv)`` with "{tmp}" filled in; numpy floating-point warnings raise."""
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    with np.errstate(over="raise", divide="raise", invalid="raise"), \
            warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def _assert_one_line(code, out, err, status, words):
    """Exit ``status``, nothing on stdout, one line on stderr holding ``words`` and no
    internal name."""
    lines = err.splitlines()
    assert code == status, err
    assert len(lines) == 1, err
    for word in words:
        assert word in lines[0], (word, lines[0])
    for name in INTERNAL:
        assert name not in lines[0]
    assert out == ""


@pytest.mark.parametrize("argv, files, words", BAD_INPUT)
def test_bad_input_one_line_exit_2(capsys, tmp_path, argv, files, words):
    _write_files(tmp_path, files)
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    _assert_one_line(*_run_cli(capsys, argv, tmp_path), 2, words)
    assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) == before  # no writes


@pytest.mark.parametrize("argv, files, words", NOT_FEASIBLE)
def test_not_feasible_one_line_exit_3(capsys, tmp_path, argv, files, words):
    _write_files(tmp_path, files)
    _assert_one_line(*_run_cli(capsys, argv, tmp_path), 3, words)


def test_one_float_step_below_the_critical_speed_has_no_steady_state(capsys, tmp_path):
    code, out, err = _run_cli(capsys, ["steady-state", "--preset", "oversteer-demo", "--vx",
                                       "27.386127875258303", "--format", "json"], tmp_path)
    assert code == 3, err
    row = json.loads(out)["rows"][0]
    assert row["steady_state"] is False and row["S_a"] is None and len(row["poles"]) == 2
    assert "--vx must be below the critical speed" in json.loads(out)["warnings"][0]


@pytest.mark.parametrize("argv, body", [
    (["steady-state", "--vehicle"], LATIN1_VEHICLE),
    (["road", "check", "--vx", "20"], LATIN1_ROAD),
], ids=["vehicle", "road"])
def test_non_utf8_file_end_to_end(tmp_path, argv, body):
    """The installed command, in its own process: one line, exit 2, no traceback."""
    path = tmp_path / "file.toml"
    path.write_bytes(body)
    proc = subprocess.run([sys.executable, "-m", "lazyveh_ctrl", *argv[:2], str(path),
                           *argv[2:]], capture_output=True, text=True)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.splitlines() == [proc.stderr.strip()]
    assert "UTF-8" in proc.stderr and str(path) in proc.stderr and proc.stdout == ""


@pytest.mark.parametrize("flag", ["--vehicle", "--plant-vehicle"])
def test_undecodable_file_is_one_line_even_if_the_library_lets_it_through(
        capsys, monkeypatch, tmp_path, flag):
    from lazyveh_ctrl import Vehicle

    def raw(path):
        raise UnicodeDecodeError("utf-8", b"\xe9", 0, 1, "invalid continuation byte")

    monkeypatch.setattr(Vehicle, "from_toml", staticmethod(raw))
    argv = ["follow", "--road", "chapter-road-2", "--vx", "22", flag, "x.toml"]
    code, out, err = _run_cli(capsys, argv, tmp_path)
    assert code == 2 and err.splitlines() == [
        f"lazyveh-ctrl: error: {flag}: vehicle file 'x.toml' is not UTF-8 text (byte 0); "
        "TOML files are UTF-8"]


# -- what a successful command prints -------------------------------------------------
def test_a_road_of_10000_joins_warns_once(capsys, tmp_path):
    (tmp_path / "zig.toml").write_text(ZIGZAG)
    code, out, err = _run_cli(capsys, ["road", "check", str(tmp_path / "zig.toml"), "--vx",
                                       "10"], tmp_path)
    assert code == 3, err  # curvature jumps: not feasible
    jumps = [line for line in out.splitlines()
             if "curvature jump" in line and line.startswith("  warning:")]
    assert jumps == ["  warning: 9,999 joins with curvature jumps; first at s = 1 m "
                     "(by 0.002 1/m): the steer must step there",
                     "  warning: static steer rate is unbounded: the steer must step at a "
                     "curvature jump (--steer-rate-max 30 deg/s)"]
    assert len(err.splitlines()) <= 1  # the road's own warning, once
    assert all(len(line) < 400 for line in (out + err).splitlines())


def test_repeated_python_warnings_are_summarised(capsys, monkeypatch):
    from lazyveh_ctrl.errors import CurvatureDiscontinuityWarning

    def noisy(args):
        for i in range(9_999):
            warnings.warn(f"curvature jumps at join {i} (s = {i + 1} m)",
                          CurvatureDiscontinuityWarning, stacklevel=1)
        for _ in range(3):
            warnings.warn("overflow encountered in multiply", RuntimeWarning, stacklevel=1)
            warnings.warn("the same\nwarning", CurvatureDiscontinuityWarning, stacklevel=1)

    monkeypatch.setattr(cli, "_cmd_presets", noisy)
    assert main(["presets"]) == 0
    assert capsys.readouterr().err.splitlines() == [
        "lazyveh-ctrl: warning: curvature jumps at join 0 (s = 1 m) (and 9,998 more like it)",
        "lazyveh-ctrl: warning: the same\\nwarning"]


def test_no_negative_zero(capsys, tmp_path):
    """a1 = a2, C1 = C2 gives K = -0.0 in floating point; S_y is -0.0 at the tangent speed."""
    (tmp_path / "car.toml").write_text(_vehicle_toml("neutral", a2=1.0))
    code, out, err = _run_cli(capsys, ["steady-state", "--vehicle", str(tmp_path / "car.toml"),
                                       "--vx", "10"], tmp_path)
    assert code == 0, err
    assert "K = 0 s^2/m^2 (neutral)" in out
    code, out, _ = _run_cli(capsys, ["steady-state", "--vx", "15"], tmp_path)
    assert code == 0
    row = out.splitlines()[-1].split()
    assert row[0] == "15" and row[1] == "0"
    assert not re.search(r"(?<![\w.])-0(?:\.0*)?(?![\w.])", out)


def test_speeds_print_with_at_most_6_significant_digits(capsys, tmp_path):
    """A near-neutral oversteer car: critical speed near 1937 m/s; a speed of 9 digits."""
    (tmp_path / "car.toml").write_text(_vehicle_toml("near-neutral", a1=1.2501, a2=1.25))
    code, out, err = _run_cli(capsys, ["steady-state", "--vehicle", str(tmp_path / "car.toml"),
                                       "--vx", "12.3456789"], tmp_path)
    assert code == 0, err
    critical = re.search(r"critical speed +(\S+) m/s", out)
    assert critical and critical[1] == "1936.57"
    assert out.splitlines()[-1].split()[0] == "12.3457"
    code, out, _ = _run_cli(capsys, ["follow", "--road", "chapter-road-2", "--vx",
                                     "21.98765432"], tmp_path)
    assert code == 0 and "at v_x = 21.9877 m/s" in out.splitlines()[0]


def test_names_with_control_characters_are_escaped(capsys, tmp_path):
    (tmp_path / "car.toml").write_text(_vehicle_toml("evil\u202eraC"))
    code, out, err = _run_cli(capsys, ["steady-state", "--vehicle", str(tmp_path / "car.toml"),
                                       "--vx", "20"], tmp_path)
    assert code == 0, err
    assert "\u202e" not in out
    assert out.splitlines()[0].startswith("vehicle 'evil\\u202eraC': K = ")


def test_help_documents_the_exit_statuses(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    for status, words in (("0", "success"), ("1", "internal failure"), ("2", "bad input"),
                          ("3", "not feasible"), ("130", "interrupted")):
        assert re.search(rf"^  {status} +{words}", out, re.MULTILINE), status
    assert main(["reproduce", "--help"]) == 0
    assert "130  interrupted" in capsys.readouterr().out


def test_ctrl_c_in_any_command_is_one_line_and_130(capsys, monkeypatch):
    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "_cmd_presets", interrupted)
    assert main(["presets"]) == 130
    assert capsys.readouterr().err == "lazyveh-ctrl: interrupted\n"


def test_plot_is_written_whole(capsys, tmp_path):
    """--plot replaces a symlink rather than writing through it, and leaves no part file."""
    elsewhere = tmp_path / "elsewhere.png"
    elsewhere.write_bytes(b"keep me")
    (tmp_path / "m.svg").symlink_to(elsewhere)
    code, _, err = _run_cli(capsys, ["maneuver", "--name", "chapter-steer-ramp", "--plot",
                                     str(tmp_path / "m.svg")], tmp_path)
    assert code == 0, err
    assert elsewhere.read_bytes() == b"keep me"
    assert not (tmp_path / "m.svg").is_symlink()
    assert (tmp_path / "m.svg").read_text().lstrip().startswith("<?xml")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["elsewhere.png", "m.svg"]


# -- reproduce: staged, locked, swapped ------------------------------------------------
def _snapshot(folder: Path) -> dict[str, bytes]:
    """The visible files of a folder and their bytes (not a lock or staging a kill left)."""
    return {p.name: p.read_bytes() for p in folder.iterdir()
            if p.is_file() and not p.name.startswith(".")}


@pytest.fixture(scope="module")
def first_report(tmp_path_factory, quick_report):
    """A copy of the session's quick report of the chapter's car, and its bytes."""
    import shutil

    folder = tmp_path_factory.mktemp("report") / "out"
    shutil.copytree(quick_report[0].out, folder)
    files = _snapshot(folder)
    assert len(files) == len(figures.FIGURES) + len(run.REPORT_FILES)
    return folder, files


# The run the kill tests start: ``python -m lazyveh_ctrl reproduce`` as a user types
# it, with one stub study and stub drawings (each figure keeps its file name and is drawn
# in milliseconds, unlike the previous report's). It stops in the figure after the first
# ``fig_1_1*`` one (it sleeps there, halfway through its figures), so the test signals
# it while it writes, whatever the machine's load.
_STUB_RUN = r"""
import dataclasses, re, runpy, signal, sys, time

import matplotlib.pyplot as plt

from lazyveh_ctrl.report import figures, numbers, studies, table

signal.signal(signal.SIGINT, signal.default_int_handler)  # as in a terminal, always
studies.STUDIES = {"mass": studies.Study("mass", lambda vehicle: vehicle.mass, ("vehicle",),
                                         "the mass")}
table.ROWS = ()
numbers.SECTIONS = (numbers.Section(("mass",), ("mass",), lambda v: v),)
stop = 1 + next(i for i, f in enumerate(figures.FIGURES) if re.match(r"fig_1_1\d", f.file))


def drawing(i):
    def draw(mass):
        if i >= stop:
            time.sleep(60.0)
        fig, ax = plt.subplots(figsize=(1, 1))
        ax.plot([0, i])
        return fig
    return draw


figures.FIGURES = tuple(dataclasses.replace(f, needs=("mass",), plot=drawing(i))
                        for i, f in enumerate(figures.FIGURES))
sys.argv = ["lazyveh-ctrl", *sys.argv[1:]]
runpy.run_module("lazyveh_ctrl", run_name="__main__", alter_sys=True)
"""


class _Run:
    """A stubbed ``lazyveh-ctrl reproduce`` in a subprocess; its stderr read line by line."""

    def __init__(self, folder: Path):
        self.proc = subprocess.Popen(
            [sys.executable, "-c", _STUB_RUN, "reproduce", "--out", str(folder)],
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        self.lines: list[str] = []
        self._queue: queue.Queue = queue.Queue()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        for line in self.proc.stderr:
            self._queue.put(line.rstrip("\n"))
        self._queue.put(None)

    def wait_for(self, pattern: str, timeout: float = 60.0) -> str:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            try:
                line = self._queue.get(timeout=0.1)
            except queue.Empty:
                continue
            if line is None:
                break
            self.lines.append(line)
            if re.search(pattern, line):
                return line
        self.proc.kill()
        raise AssertionError(f"no line matching {pattern!r}: {self.lines[-5:]}")

    def finish(self, timeout: float = 60.0) -> int:
        code = self.proc.wait(timeout)
        while (line := self._queue.get(timeout=timeout)) is not None:
            self.lines.append(line)
        return code


def _staging(folder: Path) -> list[Path]:
    return sorted(folder.glob(".lazyveh-report-staging-*"))


def test_sigkill_leaves_the_previous_report_byte_identical(first_report):
    folder, files = first_report
    other = _Run(folder)
    other.wait_for(r"\[\d+/\d+\] fig_1_1\d_\w+\.png")  # studies done, figures under way
    staged = [p for s in _staging(folder) for p in s.iterdir()]
    assert len(staged) >= 5  # it was writing, but not into the report
    other.proc.send_signal(signal.SIGKILL)
    assert other.finish() == -signal.SIGKILL
    assert _snapshot(folder) == files
    left = {p.name for p in folder.iterdir()} - set(files)
    assert all(n.startswith(".lazyveh-report") for n in left), left


def test_sigint_is_one_line_130_and_keeps_the_previous_report(first_report):
    folder, files = first_report
    other = _Run(folder)
    other.wait_for(r"\[\d+/\d+\] fig_1_1\d_\w+\.png")
    assert _staging(folder)
    other.proc.send_signal(signal.SIGINT)
    assert other.finish() == 130
    not_progress = [x for x in other.lines if not x.startswith("reproduce: [")]
    assert not_progress == ["lazyveh-ctrl: interrupted; previous report kept"]
    assert _snapshot(folder) == files
    assert not _staging(folder)  # its own staging, and any a killed run left, are gone
    assert not (folder / run.LOCK_NAME).exists()


def test_a_second_run_while_one_writes_exits_2(first_report, capsys):
    folder, files = first_report
    other = _Run(folder)
    try:
        other.wait_for(r"^reproduce: \[1/")  # it holds the lock from before its first study
        assert (folder / run.LOCK_NAME).read_text().strip() == str(other.proc.pid)
        assert main(["reproduce", "--quick", "--out", str(folder)]) == 2
        err = capsys.readouterr().err
        assert err.splitlines() == [
            f"lazyveh-ctrl: error: output folder {str(folder)!r} is being written by another "
            f"run (pid {other.proc.pid}); wait for it to finish or choose another --out"]
    finally:
        other.proc.kill()
        other.finish()
    assert _snapshot(folder) == files


# stubs: two studies, tiny figures, no rows (the writing rules, fast)
def _stub(monkeypatch, fail: BaseException | None = None, n_figures: int = 2) -> list[str]:
    import matplotlib.pyplot as plt

    def good(vehicle):
        return {"mass": vehicle.mass}

    def bad(vehicle, good):
        if fail is not None:
            raise fail
        return {"twice": 2 * good["mass"]}

    def draw(*values):
        fig, ax = plt.subplots(figsize=(1, 1))
        ax.plot([0, 1])
        return fig

    monkeypatch.setattr(studies, "STUDIES", {
        "good": studies.Study("good", good, ("vehicle",), "the good study"),
        "bad": studies.Study("bad", bad, ("vehicle", "good"), "the bad study")})
    monkeypatch.setattr(table, "ROWS", ())
    monkeypatch.setattr(numbers, "SECTIONS", (
        numbers.Section(("good",), ("good",), lambda v: v),
        numbers.Section(("bad",), ("bad",), lambda v: v)))
    specs = [figures.Figure(f"stub_{i}.png", "stub", None, ("bad",) if i == 0 else ("good",),
                            draw) for i in range(n_figures)]
    monkeypatch.setattr(figures, "FIGURES", tuple(specs))
    return [s.file for s in specs] + list(run.REPORT_FILES)


def _reproduce(capsys, folder, *flags):
    code = main(["reproduce", "--out", str(folder), "--format", "json", *flags])
    out, err = capsys.readouterr()
    return code, out, err


def test_symlinked_report_files_are_replaced_not_followed(capsys, monkeypatch, tmp_path):
    names = _stub(monkeypatch)
    folder, outside = tmp_path / "out", tmp_path / "outside"
    folder.mkdir()
    outside.mkdir()
    for name in names:
        (outside / name).write_bytes(b"not yours")
        (folder / name).symlink_to(outside / name)
    (folder / "notes.txt").write_text("mine")
    code, _, err = _reproduce(capsys, folder)
    assert code == 0, err
    assert all((outside / n).read_bytes() == b"not yours" for n in names)
    assert not any((folder / n).is_symlink() for n in names)
    assert json.loads((folder / "numbers.json").read_text())["good"] == {"mass": 1000.0}
    assert (folder / "notes.txt").read_text() == "mine"
    assert sorted(p.name for p in folder.iterdir()) == sorted([*names, "notes.txt"])


def test_a_symlinked_lock_is_refused(capsys, monkeypatch, tmp_path):
    _stub(monkeypatch)
    folder = tmp_path / "out"
    folder.mkdir()
    (tmp_path / "target").write_text("x")
    (folder / run.LOCK_NAME).symlink_to(tmp_path / "target")
    code, _, err = _reproduce(capsys, folder)
    assert code == 2 and len(err.splitlines()) == 1 and "is a symlink; remove it" in err
    assert (tmp_path / "target").read_text() == "x"


def test_a_stale_lock_of_a_dead_run_is_taken_over(capsys, monkeypatch, tmp_path):
    names = _stub(monkeypatch)
    folder = tmp_path / "out"
    folder.mkdir()
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True).stdout.strip()
    (folder / run.LOCK_NAME).write_text(f"{dead}\n")
    stale = folder / ".lazyveh-report-staging-1-dead"
    stale.mkdir()
    (stale / run._MARK_NAME).write_text("1-dead")  # a run's staging folder, marked
    (stale / "stub_0.png").write_bytes(b"half")
    code, _, err = _reproduce(capsys, folder)
    assert code == 0, err
    assert sorted(p.name for p in folder.iterdir()) == sorted(names)  # lock and staging gone


def test_a_numerical_failure_marks_the_study_failed(capsys, monkeypatch, tmp_path):
    """A study that raises ``math domain error`` for the car: a report, the study failed."""
    _stub(monkeypatch, fail=ValueError("math domain error"))
    code, out, err = _reproduce(capsys, tmp_path / "out")
    assert code == 0, err
    reason = ("the bad study: numerical failure for this vehicle (ValueError: math domain "
              "error)")
    assert json.loads(out)["skipped"] == {"stub_0.png": reason}
    data = json.loads((tmp_path / "out" / "numbers.json").read_text())
    assert data["bad"] is None and data["log"] == [reason]
    assert f"Not available for this vehicle: {reason}" in (tmp_path / "out" /
                                                            "report.md").read_text()


def test_a_bug_writes_nothing_and_keeps_the_previous_report(capsys, monkeypatch, tmp_path):
    folder = tmp_path / "out"
    _stub(monkeypatch)
    assert _reproduce(capsys, folder)[0] == 0
    before = _snapshot(folder)
    _stub(monkeypatch, fail=TypeError("a bug"))
    with pytest.raises(TypeError, match="a bug"):
        main(["reproduce", "--out", str(folder), "--preset", "oversteer-demo"])
    assert _snapshot(folder) == before
    assert sorted(folder.iterdir()) == sorted(folder / n for n in before)


def test_a_failed_run_into_a_new_folder_leaves_no_folder(capsys, monkeypatch, tmp_path):
    _stub(monkeypatch, fail=KeyboardInterrupt())
    assert main(["reproduce", "--out", str(tmp_path / "new")]) == 130
    err = capsys.readouterr().err.splitlines()
    assert [x for x in err if not x.startswith("reproduce: [")] == [
        "lazyveh-ctrl: interrupted; previous report kept"]
    assert not (tmp_path / "new").exists()


def test_a_run_killed_among_the_renames_is_finished_by_the_next(tmp_path):
    """The swap journal: the next run moves the rest of the new files in, then cleans up."""
    folder = tmp_path / "out"
    staging = folder / ".lazyveh-report-staging-7-abc"
    staging.mkdir(parents=True)
    (staging / run._MARK_NAME).write_text("7-abc")
    for name in ("a.png", "numbers.json", "report.md"):
        (folder / name).write_text("old")
        (staging / name).write_text("new")
    os.replace(staging / "a.png", folder / "a.png")  # the kill came after the first rename
    (folder / ".lazyveh-report.swap").write_text(json.dumps(
        {"staging": staging.name, "run": "7-abc",
         "files": ["a.png", "numbers.json", "report.md"]}))
    (folder / "notes.txt").write_text("mine")
    run._recover(folder, ["a.png", "b.png", "numbers.json", "report.md"])
    assert _snapshot(folder) == {"a.png": b"new", "numbers.json": b"new", "report.md": b"new",
                                 "notes.txt": b"mine"}
    assert sorted(p.name for p in folder.iterdir()) == ["a.png", "notes.txt", "numbers.json",
                                                         "report.md"]


def test_sigint_during_the_renames_waits_for_them():
    """A SIGINT inside the renames is held back and raised, saying so, after them.

    The signal is raised in this (the main) thread with ``signal.raise_signal``:
    ``os.kill`` of the own pid may land on another thread of a worker that has
    some (CI once saw it not arrive within the block), and the handler before
    the block is the default one, as in a terminal.
    """
    signal.signal(signal.SIGINT, signal.default_int_handler)
    done = False
    with pytest.raises(KeyboardInterrupt, match="the new report was written"):
        with run._sigint_deferred():
            signal.raise_signal(signal.SIGINT)
            time.sleep(0.01)
            done = True
    assert done
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


# issue 18, "reproduce trusts what it finds in --out": a forged journal and staging
def _forged_out(tmp_path, staging_kind: str, journal_names: list[str]) -> tuple[Path, Path]:
    """An --out folder with a swap journal no run wrote, built by hand; and a folder outside."""
    folder, outside = tmp_path / "out", tmp_path / "outside"
    folder.mkdir()
    outside.mkdir()
    for name in ("notes.txt", "numbers.json"):
        (folder / name).write_text(f"user's {name}")
        (outside / name).write_text(f"outside {name}")
    staging = folder / ".lazyveh-report-staging-9-forged"
    if staging_kind == "symlink":
        staging.symlink_to(outside, target_is_directory=True)
    else:  # a real folder, but no run's: no mark, or a mark with another run id
        staging.mkdir()
        (staging / "notes.txt").write_text("forged")
        (staging / "numbers.json").write_text("forged")
        if staging_kind == "other run":
            (staging / run._MARK_NAME).write_text("1-another-run")
    (folder / run._SWAP_NAME).write_text(json.dumps(
        {"staging": staging.name, "run": "9-forged", "files": journal_names}))
    return folder, outside


@pytest.mark.parametrize("staging_kind, journal_names", [
    ("symlink", ["numbers.json"]),
    ("symlink", ["notes.txt"]),
    ("unmarked", ["numbers.json"]),
    ("other run", ["numbers.json"]),
    ("other run", ["../outside/notes.txt"]),
], ids=["staging a symlink out", "a foreign file named", "staging not a run's",
        "staging of another run", "a path named"])
def test_reproduce_trusts_what_it_finds_in_out_a_forged_swap_journal(
        capsys, monkeypatch, tmp_path, staging_kind, journal_names):
    """A forged journal: refused in one line (exit 2), nothing moved in or out of --out."""
    _stub(monkeypatch)
    folder, outside = _forged_out(tmp_path, staging_kind, journal_names)
    before, beyond = _snapshot(folder), _snapshot(outside)
    code, out, err = _reproduce(capsys, folder)
    _assert_one_line(code, out, err, 2, [repr(str(folder)), run._SWAP_NAME,
                                         "no run of lazyveh-ctrl wrote", "remove the journal"])
    assert _snapshot(folder) == before and _snapshot(outside) == beyond
    assert not (folder / run.LOCK_NAME).exists() and (folder / run._SWAP_NAME).exists()


def test_reproduce_trusts_what_it_finds_in_out_a_user_folder_named_like_staging(
        capsys, monkeypatch, tmp_path):
    """A user's folder named ``.lazyveh-report-staging-*`` is not a run's: it is kept."""
    names = _stub(monkeypatch)
    folder = tmp_path / "out"
    mine = folder / ".lazyveh-report-staging-my-notes"
    mine.mkdir(parents=True)
    (mine / "draft.txt").write_text("mine")
    code, _, err = _reproduce(capsys, folder)
    assert code == 0, err
    assert (mine / "draft.txt").read_text() == "mine"
    assert sorted(p.name for p in folder.iterdir()) == sorted([*names, mine.name])


@contextlib.contextmanager
def _unprivileged():
    """Run the block as ``nobody`` if we are root (root writes into read-only folders)."""
    if os.geteuid() != 0:
        yield
        return
    os.seteuid(65534)
    try:
        yield
    finally:
        os.seteuid(0)


@pytest.fixture
def open_tmp():
    """A folder that ``nobody`` can enter (pytest's tmp_path is private to its user)."""
    path = Path(tempfile.mkdtemp(prefix="lazyveh-ro-"))
    path.chmod(0o755)
    yield path
    for p in [path, *path.rglob("*")]:
        if p.is_dir() and not p.is_symlink():
            p.chmod(0o755)
    shutil.rmtree(path)


@pytest.mark.parametrize("where, words", [
    ("ro", ["'{dir}/ro'", "cannot be written", "Permission denied"]),
    ("ro/new", ["'{dir}/ro/new'", "cannot be created", "Permission denied"]),
    ("rw", []),  # the control: the same user can write a writable folder
], ids=["read-only", "under a read-only parent", "writable"])
def test_out_read_only(capsys, monkeypatch, open_tmp, where, words):
    names = _stub(monkeypatch)
    (open_tmp / "ro").mkdir(mode=0o555)
    (open_tmp / "ro").chmod(0o555)
    (open_tmp / "rw").mkdir()
    (open_tmp / "rw").chmod(0o777)
    # Once as ourselves, so that every module the run needs is imported before the
    # switch to nobody (who cannot read root's Python installation).
    assert main(["reproduce", "--out", str(open_tmp / "warm-up")]) == 0
    shutil.rmtree(open_tmp / "warm-up")
    capsys.readouterr()
    if words:  # bad folders are refused before any study runs
        monkeypatch.setattr(studies, "STUDIES", {
            n: dataclasses.replace(s, func=_fails_if_run) for n, s in studies.STUDIES.items()})
    with _unprivileged():
        code = main(["reproduce", "--out", str(open_tmp / where)])
    err = capsys.readouterr().err
    if not words:
        assert code == 0, err
        assert sorted(p.name for p in (open_tmp / "rw").iterdir()) == sorted(names)
        return
    assert code == 2 and len(err.splitlines()) == 1, err
    for word in words:
        assert word.format(dir=open_tmp) in err
    assert list((open_tmp / "ro").iterdir()) == []


def _fails_if_run(*values):
    raise AssertionError("a study ran before the output folder was checked")



# -- issue 18: outputs that destroy or crash, start-up, messages (the CLI's side) ------
def _fifo(path: Path) -> int:
    """A FIFO at ``path`` with its reader open (non-blocking): a writer's open() returns."""
    os.mkfifo(path)
    return os.open(path, os.O_RDONLY | os.O_NONBLOCK)


def _drain(fd: int) -> bytes:
    """What was written into the FIFO of :func:`_fifo` (all of it: smaller than its buffer)."""
    chunks = []
    with contextlib.suppress(BlockingIOError):
        while chunk := os.read(fd, 1 << 16):
            chunks.append(chunk)
    os.close(fd)
    return b"".join(chunks)


def test_csv_and_plot_onto_a_character_device_or_a_fifo_write_into_it(capsys, tmp_path):
    """Before: the atomic write renamed a regular file over the FIFO (its reader got
    nothing), and over /dev/null itself when run as root."""
    import matplotlib.pyplot as plt

    argv = ["steady-state", "--vx", "20", "--csv"]
    assert _run_cli(capsys, [*argv, str(tmp_path / "file.csv")], tmp_path)[0] == 0
    reader = _fifo(tmp_path / "fifo.csv")
    code, _, err = _run_cli(capsys, [*argv, str(tmp_path / "fifo.csv")], tmp_path)
    assert code == 0, err
    assert _drain(reader) == (tmp_path / "file.csv").read_bytes()  # what a file gets
    reader = _fifo(tmp_path / "fifo.svg")
    cli._save_figure(lambda: plt.subplots(figsize=(1, 1))[0], tmp_path / "fifo.svg")
    assert _drain(reader).lstrip().startswith(b"<?xml")
    for name in ("fifo.csv", "fifo.svg"):
        assert stat.S_ISFIFO((tmp_path / name).lstat().st_mode), name  # still a FIFO
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fifo.csv", "fifo.svg", "file.csv"]
    # A character device is written the same way: the writer's decision on /dev/null,
    # which is never written (let alone renamed over) here.
    assert stat.S_ISCHR(os.stat(os.devnull).st_mode)
    assert cli._output_kind(os.devnull) == "stream"
    assert cli._output_kind(tmp_path / "file.csv") == cli._output_kind(tmp_path / "new") == "file"
    os.mknod(tmp_path / "socket", stat.S_IFSOCK | 0o600)  # neither: refused, nothing written
    _assert_one_line(*_run_cli(capsys, [*argv, str(tmp_path / "socket")], tmp_path), 2,
                     ["argument --csv", "socket", "not a file"])


def test_a_file_name_over_255_bytes_is_one_line_exit_2(capsys, tmp_path):
    """Before: OSError (ENAMETOOLONG) from _writable_file, a traceback and exit 1."""
    limit = os.pathconf(tmp_path, "PC_NAME_MAX")  # 255 bytes on Linux file systems
    for flag, suffix in (("--csv", ".csv"), ("--plot", ".png")):
        name = "x" * (limit + 1 - len(suffix)) + suffix
        argv = ["maneuver", "--name", "chapter-steer-ramp", flag, str(tmp_path / name)]
        _assert_one_line(*_run_cli(capsys, argv, tmp_path), 2,
                         [f"argument {flag}", "File name too long"])
    # the control: a name of the limit (in UTF-8 bytes) is written, though a part file
    # named after it would be longer
    name = "\u00e9" * ((limit - 4) // 2) + ".csv"
    assert limit - 1 <= len(os.fsencode(name)) <= limit
    code, _, err = _run_cli(capsys, ["steady-state", "--vx", "20", "--csv",
                                     str(tmp_path / name)], tmp_path)
    assert code == 0, err
    assert [p.name for p in tmp_path.iterdir()] == [name]
    assert (tmp_path / name).read_text().startswith("v_x [m/s],")


def test_plot_pgf_without_its_tex_is_one_line_exit_2(capsys, monkeypatch, tmp_path):
    """Before: the run, then RuntimeError "'xelatex' not found" from savefig (exit 1)."""
    import shutil

    import matplotlib

    monkeypatch.setattr(shutil, "which", lambda cmd, *args, **kwargs: None)  # no TeX here
    tex = matplotlib.rcParams["pgf.texsystem"]
    argv = ["maneuver", "--name", "chapter-steer-ramp", "--plot", str(tmp_path / "m.pgf")]
    _assert_one_line(*_run_cli(capsys, argv, tmp_path), 2,
                     ["argument --plot", f"needs {tex}", ".pdf"])
    assert list(tmp_path.iterdir()) == []


def _stdout_to(monkeypatch, target: str):
    """sys.stdout on a full disk, a pipe whose reader is gone, or closed."""
    if target == "closed":
        monkeypatch.setattr(sys, "stdout", None)
        return
    if target == "full disk":
        stream = open("/dev/full", "w")  # noqa: SIM115 (closed below)
    else:
        read, write = os.pipe()
        os.close(read)
        stream = os.fdopen(write, "w")
    monkeypatch.setattr(sys, "stdout", stream)
    return stream


@pytest.mark.parametrize("target, words", [
    ("full disk", "No space left on device"), ("closed pipe", "Broken pipe"),
    ("closed", "it is closed")])
@pytest.mark.parametrize("argv", [["presets"], ["road", "check", "chapter-road-2", "--vx", "20",
                                                "--csv", "-"]], ids=["table", "csv -"])
def test_a_full_disk_or_a_closed_pipe_on_stdout_is_one_line_exit_2(
        capsys, monkeypatch, target, words, argv):
    """Before: OSError (a traceback, exit 1) from print on /dev/full, and at exit from
    Python's flush of what was buffered; nothing (exit 0) with stdout closed."""
    stream = _stdout_to(monkeypatch, target)
    try:
        code = main(argv)
    finally:
        if stream is not None:
            with contextlib.suppress(OSError):
                stream.close()  # what is still buffered went to /dev/null: no error
    err = capsys.readouterr().err
    assert code == 2 and err.splitlines() == [
        f"lazyveh-ctrl: error: cannot write to stdout: {words}"], err


def test_a_full_disk_on_stdout_end_to_end(tmp_path):
    """The process, where Python's own flush at exit would report it once more."""
    with open("/dev/full", "w") as full:
        proc = subprocess.run([sys.executable, "-m", "lazyveh_ctrl", "presets"], stdout=full,
                              stderr=subprocess.PIPE, text=True)
    assert proc.returncode == 2
    assert proc.stderr == "lazyveh-ctrl: error: cannot write to stdout: No space left on device\n"


def test_a_non_ascii_vehicle_name_on_an_ascii_stdout_prints_escaped(capsys, monkeypatch,
                                                                     tmp_path):
    """Before: UnicodeEncodeError from print (a traceback) with stdout ASCII (LANG=C
    without Python's UTF-8 mode)."""
    import io

    (tmp_path / "car.toml").write_text(_vehicle_toml("caf\u00e9 \u03bb"), encoding="utf-8")
    argv = ["steady-state", "--vehicle", str(tmp_path / "car.toml"), "--vx", "20"]
    code, out, err = _run_cli(capsys, argv, tmp_path)  # UTF-8: as is
    assert code == 0, err
    assert out.startswith("vehicle caf\u00e9 \u03bb: K = ")
    raw = io.BytesIO()
    monkeypatch.setattr(sys, "stdout", io.TextIOWrapper(raw, encoding="ascii"))
    assert main(argv) == 0, capsys.readouterr().err
    sys.stdout.flush()
    text = raw.getvalue().decode("ascii")
    assert text.startswith("vehicle caf\\xe9 \\u03bb: K = ")
    assert text.splitlines()[1:] == out.splitlines()[1:]  # the rest as on UTF-8


_INTERRUPT_ON_IMPORT = r'''
import os, signal, sys


class InterruptOn:
    """Ctrl-C at the first import of one module, from inside an exec() of a string, as
    when it comes while scipy's array-API shim (or a dataclass) runs one."""

    def find_spec(self, name, path=None, target=None):
        if name == os.environ["LAZYVEH_TEST_INTERRUPT_ON"]:
            sys.meta_path.remove(self)
            exec("os.kill(os.getpid(), signal.SIGINT)\nwhile True: pass")


signal.signal(signal.SIGINT, signal.default_int_handler)  # as in a terminal, always
sys.meta_path.insert(0, InterruptOn())
'''


def _interrupted_run(tmp_path, module: str, cmd: list[str]) -> subprocess.CompletedProcess:
    """``cmd`` in a process whose import of ``module`` is interrupted (a sitecustomize)."""
    (tmp_path / "sitecustomize.py").write_text(_INTERRUPT_ON_IMPORT)
    root = Path(cli.__file__).parents[1]
    env = dict(os.environ, LAZYVEH_TEST_INTERRUPT_ON=module,
               PYTHONPATH=os.pathsep.join([str(tmp_path), str(root),
                                           os.environ.get("PYTHONPATH", "")]))
    return subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=60)


def _entry_point() -> list[str]:
    """The ``lazyveh-ctrl`` command as pip wrote it from pyproject's [project.scripts].

    Read from the installed package's metadata (a wheel install has no pyproject.toml
    beside the package).
    """
    from importlib.metadata import entry_points

    (script,) = entry_points(group="console_scripts", name="lazyveh-ctrl")
    module, func = script.value.split(":")
    return [sys.executable, "-c", f"import sys; from {module} import {func}; "
                                  f"sys.argv[0] = 'lazyveh-ctrl'; sys.exit({func}())"]


@pytest.mark.parametrize("how", ["python -m", "entry point"])
def test_ctrl_c_in_the_start_up_imports_is_one_line_and_130(tmp_path, how):
    """Before: a 30-line KeyboardInterrupt traceback from the import of numpy (exit -2 or 1):
    the CLI imported it before main() handled Ctrl-C."""
    cmd = ([sys.executable, "-m", "lazyveh_ctrl"] if how == "python -m" else _entry_point())
    proc = _interrupted_run(tmp_path, "numpy", [*cmd, "presets"])
    assert (proc.returncode, proc.stderr, proc.stdout) == (
        130, "lazyveh-ctrl: interrupted\n", "")


def test_sigint_during_maneuver_is_one_line_and_130(tmp_path):
    """Before: exit -2 (killed by the signal) after the line: ``python -m`` ends by SIGINT
    once a KeyboardInterrupt has left an exec() (scipy's, as maneuver imports control)."""
    proc = _interrupted_run(tmp_path, "control", [sys.executable, "-m", "lazyveh_ctrl",
                                                  "maneuver", "--name", "chapter-steer-ramp"])
    assert (proc.returncode, proc.stderr, proc.stdout) == (
        130, "lazyveh-ctrl: interrupted\n", "")


# one run of every command, each stopped by Ctrl-C in its body
_EVERY_COMMAND = {
    "_cmd_steady_state": ["steady-state"], "_cmd_presets": ["presets"],
    "_cmd_maneuver": ["maneuver", "--name", "chapter-steer-ramp"],
    "_cmd_icr": ["icr", "--x0", "0", "--y0", "50"],
    "_cmd_follow": ["follow", "--road", "chapter-road-2", "--vx", "20"],
    "_cmd_road_check": ["road", "check", "chapter-road-2", "--vx", "20"],
    "_cmd_reproduce": ["reproduce", "--out", "{tmp}/report"],
    "_cmd_reproduction_docs": ["reproduction-docs", "{tmp}"],
    "_cmd_handling_diagram": ["handling-diagram"], "_cmd_margins": ["margins", "--vx", "20"],
    "_cmd_test": ["test", "iso4138"], "_cmd_identify": ["identify", "drive.csv"],
    "_cmd_road_export": ["road", "export", "chapter-road-2", "--to", "{tmp}/road.xodr"]}


def test_ctrl_c_in_every_command_is_one_line_and_130(capsys, monkeypatch, tmp_path):
    assert set(_EVERY_COMMAND) == {n for n in vars(cli) if n.startswith("_cmd_")}

    def interrupted(args):
        raise KeyboardInterrupt

    for name, argv in _EVERY_COMMAND.items():
        monkeypatch.setattr(cli, name, interrupted)
        code, out, err = _run_cli(capsys, argv, tmp_path)
        kept = "; previous report kept" if name == "_cmd_reproduce" else ""
        assert (code, out, err) == (130, "", f"lazyveh-ctrl: interrupted{kept}\n"), name
    assert list(tmp_path.iterdir()) == []


# Messages and types: the CLI names its flags, never a library argument the user did not
# type, and prints numbers plainly. (argv, files, words the line holds, words it must not)
_PROFILE = "[profile]\ns = {s}\nv_x = [20.0, 20.0, 20.0, 20.0]\n"
NAMED_FLAGS = [
    pytest.param(["icr", "--x0", "0", "--y0", "50", "--ay-max", "0.01"], {},
                 ["--ay-max = 0.01 m/s^2"], ["a_y_max"], id="icr: a_y_max"),
    pytest.param(["icr", "--x0", "1e9", "--y0", "50"], {}, ["--vx-range = [1, 60] m/s"],
                 ["v_x_range"], id="icr: v_x_range"),
    pytest.param(["icr", "--x0", "-1.4", "--y0", "2"], {}, ["the steer limit = 0.523599 rad"],
                 ["delta_max"], id="icr: delta_max (no flag)"),
    pytest.param(["icr", "--x0", "-5", "--y0", "50", "--preset", "oversteer-demo"], {},
                 ["v_x^2 = -400.829", "no real forward speed"], ["v_x_squared"],
                 id="icr: v_x_squared"),
    pytest.param(["road", "check", "chapter-road-2", "--speed-profile", "limit", "--ay-max",
                  "1e-12"], {}, ["--ay-max = 1e-12 m/s^2 allows only"], ["a_y_max"],
                 id="speed profile limit: a_y_max"),
    pytest.param(["maneuver", "--name", "chapter-steer-ramp", "--engine", "fast", "--tire",
                  "fiala", "--mu", "0.9"], {},
                 ["--engine 'fast' is", "use --engine 'scipy' or 'control', or leave --engine "
                  "unset"], ["engine=", "None"], id="engine: the API's engine='scipy', None"),
    pytest.param(["maneuver", "--file", "{tmp}/m.toml"],
                 {"m.toml": MANEUVER.replace("25.0]", "2000.0]")},
                 ["--file: ", "v_x must be", "got 2000.0"], [], id="maneuver file: a speed"),
    pytest.param(["follow", "--road", "chapter-road-2", "--speed-profile", "{tmp}/p.toml"],
                 {"p.toml": _PROFILE.format(s="[5.0, 300.0, 600.0, 1000.0]")},
                 ["got 5.0 m"], ["np."], id="profile: a numpy scalar"),
    pytest.param(["road", "check", "chapter-road-2", "--speed-profile", "{tmp}/p.toml"],
                 {"p.toml": _PROFILE.format(s="[0.0, 500.0, 400.0, 1000.0]")},
                 ["s[1] = 500.0 m and s[2] = 400.0 m"], ["np."], id="profile: numpy scalars"),
]


@pytest.mark.parametrize("argv, files, words, never", NAMED_FLAGS)
def test_messages_name_the_cli_flags_and_print_plain_numbers(capsys, tmp_path, argv, files,
                                                             words, never):
    """Before: 'a_y_max = 0.01', 'v_x_range = [1, 60]', 'delta_max', 'v_x_squared',
    np.float64(5.0), and a maneuver file's bad speed without its flag."""
    _write_files(tmp_path, files)
    code, out, err = _run_cli(capsys, argv, tmp_path)
    _assert_one_line(code, out, err, 2, words)
    for word in never:
        assert word not in err, (word, err)


def test_an_error_renames_the_arguments_it_mentions():
    from lazyveh_ctrl.errors import InfeasibleICRError, LazyVehError

    exc = InfeasibleICRError("needs |a_y| = 4.5 m/s^2, above a_y_max = 0.01 m/s^2 (a_y_max_2)",
                             mentions=("a_y_max",))
    named = exc.named({"a_y_max": "--ay-max", "v_x": "--vx"})
    assert type(named) is InfeasibleICRError and named.mentions == ("--ay-max",)
    assert str(named) == "needs |a_y| = 4.5 m/s^2, above --ay-max = 0.01 m/s^2 (a_y_max_2)"
    assert exc.named({"v_x": "--vx"}) is exc
    with pytest.raises(TypeError, match="must name 'v_x_range'"):
        LazyVehError("the speed is outside the range", mentions=("v_x_range",))


def test_the_critical_speed_hint_only_when_it_is_the_cause(capsys, tmp_path):
    """Before: 'is v_x above the critical speed of the car?' for a stable car driven past
    the bound by a 1000-rad steer or a 1 mm radius."""
    from lazyveh_ctrl import Maneuver, Vehicle, simulate
    from lazyveh_ctrl.errors import DivergenceError

    _write_files(tmp_path, {
        "steer.toml": MANEUVER.replace("0.02, 0.02]", "1000.0, 1000.0]"),
        "tight.toml": 'name = "tight"\n[[segments]]\ntype = "arc"\nlength = 5.0\n'
                      "curvature = 1000.0\n"})
    stable = "the car is stable there (v_x up to 20 m/s, it has no critical speed)"
    for argv in (["maneuver", "--file", "{tmp}/steer.toml"],
                 ["follow", "--road", "{tmp}/tight.toml", "--vx", "20", "--no-check"]):
        code, _, err = _run_cli(capsys, argv, tmp_path)
        line = err.splitlines()[-1]
        assert code == 2 and "passed 1000" in line and stable in line, err
        assert "critical speed of the car" not in line
    # the control: above the critical speed the hint is the cause, with both speeds
    car = Vehicle.from_preset("oversteer-demo")
    with pytest.raises(DivergenceError, match=r"v_y passed 1000 m/s at t = 5\.2\d* s; the "
                       r"motion diverges: v_x reaches 40 m/s, near or above the critical "
                       r"speed 27\.3861 m/s of the car$"):
        simulate(car, Maneuver([0.0, 1.0, 8.0], [40.0] * 3, [0.0, 0.01, 0.01], x0=np.zeros(5)))


def test_use_a_larger_dt_names_the_cli_dt_flag(capsys, tmp_path):
    """Before: 'use a larger dt' (maneuver) and 'run follow_road with a larger dt' (follow),
    with no dt flag to give; now both commands take --dt, and the messages name it."""
    from lazyveh_ctrl.follow import FollowOptions

    _write_files(tmp_path, {"long.toml": MANEUVER.replace("4.0]", "5e5]")})
    for argv, words in (
            (["maneuver", "--file", "{tmp}/long.toml"],
             ["step --dt = 0.01 s", "use a larger --dt (or a shorter maneuver)"]),
            (["follow", "--road", "chapter-road-2", "--vx", "20", "--dt", "1e-9"],
             ["steps of --dt = 1e-09 s", "use a larger --dt"]),
            (["maneuver", "--name", "chapter-steer-ramp", "--dt", "0"],
             ["--dt must be finite and > 0 s, got 0.0"])):
        code, out, err = _run_cli(capsys, argv, tmp_path)
        _assert_one_line(code, out, err, 2, words)
        assert not re.search(r"(?<!-)\bdt\b", err) and "follow_road" not in err, err
    # the default step is the library's, and --dt at it changes nothing
    argv = ["maneuver", "--name", "chapter-steer-ramp", "--format", "json", "--series"]
    code, default, err = _run_cli(capsys, argv, tmp_path)
    assert code == 0, err
    assert _run_cli(capsys, [*argv, "--dt", "0.01"], tmp_path)[1] == default
    assert main(["follow", "--help"]) == 0
    assert FollowOptions().dt == 0.01 and "[s] (default: 0.01)" in " ".join(
        capsys.readouterr().out.split())


_NUMPY_VALUES = {  # a library call with a numpy value it refuses: the words of the message
    "Vehicle": ("car.replace(mass=np.float64(-1.0))", "got -1.0"),
    "Vehicle nan": ("car.replace(mass=np.float64('nan'))", "got nan"),
    "SpeedProfile start": ("SpeedProfile(s=np.array([5.0, 10.0]), v_x=np.full(2, 20.0))",
                           "got 5.0 m"),
    "SpeedProfile order": ("SpeedProfile(s=np.array([0.0, 10.0, 5.0]), v_x=np.full(3, 20.0))",
                           "s[1] = 10.0 m and s[2] = 5.0 m"),
    "Line": ("roads.Line(length=np.float64(-1.0))", "got -1.0"),
    "Tire": ("car.tire.with_law('fiala', np.float64('nan'))", "got nan"),
    "nonlinear_steady_state": (
        "nonlinear.nonlinear_steady_state(car, 20.0, np.float64('nan'))", "got nan"),
}


@pytest.mark.parametrize("case", _NUMPY_VALUES)
def test_messages_print_numpy_values_as_plain_numbers(case):
    """Before: np.float64(-1.0), np.float64(nan) in the library's own messages (the CLI
    prints every message under errors.plain_numbers)."""
    from lazyveh_ctrl import Vehicle, nonlinear, roads
    from lazyveh_ctrl.errors import LazyVehError, plain
    from lazyveh_ctrl.speed_profile import SpeedProfile

    call, words = _NUMPY_VALUES[case]
    names = {"np": np, "car": Vehicle.from_preset("chapter"), "roads": roads,
             "nonlinear": nonlinear, "SpeedProfile": SpeedProfile}
    with pytest.raises(LazyVehError) as info:
        eval(call, names)
    assert words in str(info.value) and "np." not in str(info.value), str(info.value)
    assert plain((np.float64(5.0), np.array([1.0, np.nan]))) == "(5.0, array([ 1., nan]))"
