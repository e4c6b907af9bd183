import json
import subprocess
import sys

import numpy as np
import pytest

from lazyveh_ctrl import Vehicle, handling, lateral_plant
from lazyveh_ctrl.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_steady_state_json_matches_independent(capsys, tmp_path):
    body = ("[vehicle]\nmass = 1400.0\na1 = 1.4\na2 = 1.1\nyaw_inertia = 2100.0\n"
            "cornering_stiffness_front = 70000.0\ncornering_stiffness_rear = 80000.0\n")
    path = tmp_path / "over.toml"
    path.write_text(body)
    car = Vehicle.from_toml(path)
    assert car.stability_factor < 0
    code, out, err = run(capsys, "steady-state", "--vehicle", str(path), "--vx", "5", "12",
                         "--format", "json")
    assert code == 0, err
    data = json.loads(out)
    assert data["steer_behaviour"] == "oversteer"
    assert data["critical_speed"] == pytest.approx(np.sqrt(-1 / car.stability_factor))
    assert data["characteristic_speed"] is None
    for row in data["rows"]:
        plant = lateral_plant(car, row["v_x"])
        x = -np.linalg.solve(plant.A, plant.B[:, 0])
        ref = plant.C @ x + plant.D[:, 0]
        got = [row[k] for k in ("S_y", "S_r", "S_beta", "S_a", "S_kappa")]
        np.testing.assert_allclose(got, ref, rtol=1e-12)
        poles = np.sort_complex([complex(*p) for p in row["poles"]])
        np.testing.assert_allclose(poles, np.sort_complex(np.linalg.eigvals(plant.A)))


def test_steady_state_table_and_defaults(capsys):
    code, out, _ = run(capsys, "steady-state", "--preset", "chapter", "--vx", "10", "15",
                       "20", "25")
    assert code == 0
    assert "understeer" in out and "136.36" in out
    code, out, _ = run(capsys, "steady-state", "--preset", "oversteer-demo", "--format",
                       "json")
    data = json.loads(out)
    v_c = handling(Vehicle.from_preset("oversteer-demo")).critical_speed
    assert all(row["v_x"] < v_c for row in data["rows"]) and data["rows"]


@pytest.mark.parametrize("argv, pattern", [
    (["steady-state", "--vx", "0"], "--vx must be finite, between 0.001 and 1000 m/s, got 0.0"),
    (["steady-state", "--vx", "nan"], "finite"),
    (["steady-state", "--preset", "nope"], "unknown vehicle preset"),
    (["steady-state", "--vehicle", "/nonexistent.toml"], "cannot be read"),
    (["steady-state", "--preset", "oversteer-demo", "--vx", "40"], "critical speed"),
    (["steady-state", "--vx", "abc"], "argument --vx: expected a number"),
    (["frobnicate"], "invalid choice"),
])
def test_bad_input_one_line_exit_2(capsys, argv, pattern):
    code, out, err = run(capsys, *argv)
    assert code == 2
    assert len(err.strip().splitlines()) == 1
    assert pattern in err
    assert "Traceback" not in err


def test_presets_and_module_entry(capsys):
    code, out, _ = run(capsys, "presets")
    assert code == 0 and "cadillac-srx" in out
    proc = subprocess.run([sys.executable, "-m", "lazyveh_ctrl", "steady-state", "--vx", "-1"],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr


def test_maneuver_json(capsys, tmp_path):
    png = tmp_path / "m.png"
    code, out, err = run(capsys, "maneuver", "--name", "chapter-speed-ramp", "--format", "json",
                         "--plot", str(png))
    assert code == 0, err
    data = json.loads(out)
    assert set(data["signals"]) == {"v_y", "r", "a_y", "beta", "kappa", "x_0", "y_0"}
    rec = data["signals"]["a_y"]
    assert {"max_abs_error", "t_of_max", "lag_ls", "lag_analytic"} <= set(rec)
    assert np.degrees(data["inputs"]["delta"][0]) == pytest.approx(2.06, abs=0.005)
    assert data["inputs"]["initial_state"]["v_y"] == pytest.approx(0.11, abs=0.005)
    assert png.stat().st_size > 10_000


def test_maneuver_engines_agree(capsys):
    outs = []
    for engine in ("fast", "scipy"):
        code, out, _ = run(capsys, "maneuver", "--name", "chapter-steer-ramp", "--engine",
                           engine, "--format", "json")
        assert code == 0
        outs.append(json.loads(out)["signals"]["r"]["max_abs_error"])
    assert outs[0] == pytest.approx(outs[1], abs=1e-8)


def test_icr_cli(capsys):
    from lazyveh_ctrl import steady_state_gains

    code, out, _ = run(capsys, "icr", "--x0", "0.5", "--y0", "60", "--ay-max", "6",
                       "--format", "json")
    assert code == 0
    data = json.loads(out)
    car = Vehicle.from_preset("chapter")
    s = steady_state_gains(car, data["v_x"])
    beta, kappa = data["delta"] * s[2], data["delta"] * s[4]
    assert -np.sin(beta) / kappa == pytest.approx(0.5, rel=1e-9)
    assert np.cos(beta) / kappa == pytest.approx(60.0, rel=1e-9)
    code, _, err = run(capsys, "icr", "--x0", "-5", "--y0", "60")
    assert code == 2 and "rear axle" in err and len(err.strip().splitlines()) == 1


def test_follow_json_matches_library(capsys):
    from lazyveh_ctrl import follow_road, roads

    code, out, err = run(capsys, "follow", "--road", "chapter-road-2", "--vx", "22", "--law",
                         "inverse", "--format", "json")
    assert code == 0, err
    data = json.loads(out)
    for key in ("max_cross_track_error", "rms_cross_track_error", "final_heading_error",
                "max_steer", "max_steer_rate", "max_lateral_acceleration", "feasible",
                "warnings"):
        assert key in data
    ref = follow_road(Vehicle.from_preset("chapter"), roads.chapter_road_2(), 22.0,
                      law="inverse")
    assert data["max_cross_track_error"] == pytest.approx(ref.max_cross_track_error,
                                                          rel=1e-12)
    assert data["feasible"] is True


def test_follow_with_plant_file_and_feedback(capsys, tmp_path):
    car = Vehicle.from_preset("chapter")
    worn = car.replace(cornering_stiffness_rear=0.8 * car.cornering_stiffness_rear,
                       cornering_stiffness_front=1.2 * car.cornering_stiffness_front)
    body = "[vehicle]\n" + "\n".join(
        f"{k} = {getattr(worn, k)!r}" for k in ("mass", "a1", "a2", "yaw_inertia",
                                                "cornering_stiffness_front",
                                                "cornering_stiffness_rear")) + "\n"
    path = tmp_path / "worn.toml"
    path.write_text(body)
    code, out, err = run(capsys, "follow", "--road", "chapter-road-2", "--vx", "22", "--law",
                         "inverse", "--feedback", "lqr", "--plant-vehicle", str(path),
                         "--format", "json")
    assert code == 0, err
    assert json.loads(out)["max_cross_track_error"] <= 0.1


def test_road_check_and_refusal(capsys):
    code, out, _ = run(capsys, "road", "check", "chapter-road-1", "--vx", "20", "--format",
                       "json")
    assert code == 0
    data = json.loads(out)
    assert data["feasible"] is False
    assert data["max_speed"] == pytest.approx(np.sqrt(0.5 * 9.81 * 80.0), rel=1e-9)
    code, _, err = run(capsys, "follow", "--road", "chapter-road-1", "--vx", "20")
    assert code == 2 and "--no-check" in err and len(err.strip().splitlines()) == 1
    code, _, err = run(capsys, "follow", "--road", "nowhere", "--vx", "20")
    assert code == 2 and "--road must be" in err
    code, _, err = run(capsys, "road", "check", "/missing.toml", "--vx", "20")
    assert code == 2 and "Traceback" not in err


HEAVY = ("control", "matplotlib", "sympy")  # and scipy.signal
LEAN_COMMANDS = [
    ("--help",),
    ("presets",),
    ("steady-state", "--preset", "chapter", "--vx", "20"),
    ("steady-state", "--preset", "oversteer-demo", "--format", "json"),
    ("icr", "--x0", "0.5", "--y0", "80"),
    ("road", "check", "chapter-road-2", "--vx", "18"),
]


def _imported(argv):
    """Modules a whole CLI process imports, from `python -X importtime`."""
    proc = subprocess.run([sys.executable, "-X", "importtime", "-m", "lazyveh_ctrl", *argv],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-2000:]
    names = set()
    for line in proc.stderr.splitlines():
        if line.startswith("import time:") and "|" in line:
            names.add(line.rsplit("|", 1)[1].strip())
    assert "lazyveh_ctrl.cli" in names  # the parse found the import lines
    return names


@pytest.mark.parametrize("argv", LEAN_COMMANDS, ids=" ".join)
def test_lean_commands_import_no_heavy_package(argv):
    names = _imported(argv)
    heavy = sorted(n for n in names if n.split(".")[0] in HEAVY
                   or n == "scipy.signal" or n.startswith("scipy.signal."))
    assert not heavy, f"lazyveh-ctrl {' '.join(argv)} imports {heavy}"


def test_simulating_commands_do_import_control():
    """The check above can fail: a command that simulates shows python-control."""
    names = _imported(["follow", "--road", "chapter-road-2", "--vx", "22", "--law", "static"])
    assert "control" in names and "sympy" not in names
