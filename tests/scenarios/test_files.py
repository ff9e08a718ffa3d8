"""Scenario files: the format, and every class of validation error through the CLI."""

import math
from pathlib import Path

import numpy as np
import pytest

from pncag.experiments.reproduce import run_scenario
from pncag.cli import main
from pncag.core.navigation import NavigationLaw
from pncag.scenarios.cases import paper_case
from pncag.scenarios.files import ScenarioError, load_scenario, parse_scenario
from pncag.model import FixedGain, PaperOptimalGain

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

VALID = """
name = "t"
[ownship]
position = [0.0, 0.0]
goal = [0.0, 20000.0]
speed = 100.0
heading_deg = 90.0

[[obstacles]]
position = [-10000.0, 10000.0]
velocity = [100.0, 0.0]

[guidance]
safety_radius = 1000.0
nav_constant = 3.0

[simulation]
dt = 0.1
t_max = 600.0
"""


def _with(old: str, new: str) -> str:
    assert old in VALID
    return VALID.replace(old, new)


@pytest.mark.slow
def test_example_case_I_file_equals_built_in_case():
    from_file = load_scenario(EXAMPLES / "case_I.toml")
    built_in = paper_case("I")
    assert from_file.encounter.obstacle_position == built_in.encounter.obstacle_position
    for a, b in zip(from_file.encounter.obstacle_velocity + from_file.encounter.ownship_velocity,
                    built_in.encounter.obstacle_velocity + built_in.encounter.ownship_velocity):
        assert a == pytest.approx(b, abs=1e-12)
    assert run_scenario(from_file).min_separation[0] == pytest.approx(run_scenario(built_in).min_separation[0], rel=1e-9)


def test_degrees_are_converted_once():
    s = parse_scenario(_with("heading_deg = 90.0", "heading = 1.5707963267948966"))
    t = parse_scenario(VALID)
    assert s.encounter.ownship_velocity == pytest.approx(t.encounter.ownship_velocity)
    nav = parse_scenario(VALID + '\n[navigation]\nlaw = "pn"\nmax_turn_rate_deg = 6.0\n').navigation
    assert nav.law is NavigationLaw.PN and nav.max_turn_rate == pytest.approx(math.radians(6.0))


def test_weight_K_selects_paper_gain_and_defaults_apply():
    s = parse_scenario(_with("nav_constant = 3.0", "weight_K = 0.5"))
    assert s.guidance.gain == PaperOptimalGain(0.5)
    minimal = parse_scenario(VALID.split("[guidance]")[0])
    assert minimal.guidance.safety_radius == 1000.0 and minimal.guidance.gain == FixedGain(3.0)
    assert minimal.simulation.dt == 0.1 and minimal.guidance.accel_limit is None


def test_every_problem_is_reported_at_once():
    text = _with("speed = 100.0", "speed = nan").replace("safety_radius = 1000.0", "safety_radius = -5.0")
    text = text.replace("dt = 0.1", "dt = 0.0").replace("[ownship]", "[ownship]\ncolour = 'red'")
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text, source="x.toml")
    fields = {p.field for p in info.value.problems}
    assert {"ownship.speed", "guidance.safety_radius", "simulation.dt", "ownship.colour"} <= fields
    assert str(info.value).startswith("x.toml: 4 problems")


# (description, file text, field path in the message, fragment of the message)
BAD_FILES = [
    ("non-finite number", _with("speed = 100.0", "speed = nan"), "ownship.speed", "expected a finite number, found nan"),
    ("non-finite vector", _with("goal = [0.0, 20000.0]", "goal = [0.0, inf]"), "ownship.goal[1]", "expected a finite number"),
    ("R_P <= 0", _with("safety_radius = 1000.0", "safety_radius = 0.0"), "guidance.safety_radius", "R_P > 0"),
    ("zero ownship speed", _with("speed = 100.0", "speed = 0.0"), "ownship.speed", "non-zero ownship speed"),
    ("zero ownship velocity", _with("speed = 100.0\nheading_deg = 90.0", "velocity = [0.0, 0.0]"), "ownship.velocity", "non-zero ownship speed"),
    ("start inside the safety circle", _with("position = [-10000.0, 10000.0]", "position = [300.0, 400.0]"), "ownship.position", "outside the safety circle"),
    ("K above range", _with("nav_constant = 3.0", "weight_K = 1.0"), "guidance.weight_K", "K in [0, 1)"),
    ("K below range", _with("nav_constant = 3.0", "weight_K = -0.1"), "guidance.weight_K", "K in [0, 1)"),
    ("N <= 1", _with("nav_constant = 3.0", "nav_constant = 1.0"), "guidance.nav_constant", "eq. (10)"),
    ("dt <= 0", _with("dt = 0.1", "dt = -0.1"), "simulation.dt", "expected a time > 0 s"),
    ("dt >= t_max", _with("dt = 0.1", "dt = 700.0"), "simulation.dt", "dt < t_max = 600 s"),
    ("unknown key", _with("speed = 100.0", "speed = 100.0\nsped = 3.0"), "ownship.sped", "unknown key"),
    ("unknown table", VALID + "\n[guidence]\nsafety_radius = 3.0\n", "guidence", "unknown key"),
    ("missing key", _with("position = [0.0, 0.0]\n", ""), "ownship.position", "missing"),
    ("missing table", VALID.replace("[[obstacles]]", "[other]").replace("[other]", "").replace("position = [-10000.0, 10000.0]\nvelocity = [100.0, 0.0]", ""), "obstacles", "missing"),
    ("missing heading", _with("heading_deg = 90.0\n", ""), "ownship.heading", "missing"),
    ("wrong type", _with("speed = 100.0", 'speed = "fast"'), "ownship.speed", "expected a number, found string 'fast'"),
    ("wrong vector length", _with("goal = [0.0, 20000.0]", "goal = [0.0, 20000.0, 5.0]"), "ownship.goal", "a list of 2 numbers, as ownship.position has, found a list of 3 items"),
    ("boolean for number", _with("dt = 0.1", "dt = true"), "simulation.dt", "found boolean true"),
    ("both N and K", _with("nav_constant = 3.0", "nav_constant = 3.0\nweight_K = 0.5"), "guidance.nav_constant", "found both"),
    ("a second obstacle at the start", VALID + "\n[[obstacles]]\nposition = [1.0, 2.0]\nvelocity = [1.0, 0.0]\n",
     "obstacles[1].position", "a start outside the safety circle of the obstacle"),
    ("a second obstacle without speed", VALID + "\n[[obstacles]]\nposition = [1.0, 20000.0]\n", "obstacles[1].velocity",
     "missing"),
    ("turn rate <= 0", VALID + "\n[navigation]\nmax_turn_rate_deg = -3.0\n", "navigation.max_turn_rate_deg", "expected a turn rate > 0, found -3.0"),
    ("navigation gain <= 0", VALID + "\n[navigation]\ngain = 0.0\n", "navigation.gain", "expected a number > 0, found 0.0"),
    ("bad navigation law", VALID + '\n[navigation]\nlaw = "zigzag"\n', "navigation.law", "one of 'pursuit', 'pn'"),
    ("invalid TOML", VALID + "\nspeed = = 3\n", "<file>", "expected valid TOML"),
]


@pytest.mark.parametrize("description, text, field, fragment", BAD_FILES, ids=[b[0] for b in BAD_FILES])
def test_bad_file_exits_2_with_named_field(tmp_path, capsys, description, text, field, fragment):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    code = main(["simulate", str(path), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2
    assert (f"{path}: {field}: " if field != "<file>" else f"{path}: expected") in err  # a problem of the whole file
    assert fragment in err
    assert "Traceback" not in err
    assert not (tmp_path / "out").exists()  # nothing written for a rejected file


def test_unreadable_files(tmp_path, capsys):
    assert main(["simulate", str(tmp_path / "absent.toml")]) == 2
    assert "absent.toml: expected a readable scenario file, found no such file" in capsys.readouterr().err
    assert main(["simulate", str(tmp_path)]) == 2
    assert "found a directory" in capsys.readouterr().err
    binary = tmp_path / "bin.toml"
    binary.write_bytes(b"\xff\xfe\x00")
    assert main(["simulate", str(binary)]) == 2
    assert "expected UTF-8 text" in capsys.readouterr().err


def test_library_api_rejects_bad_values_by_name():
    from pncag.model import Encounter, GuidanceConfig, SimulationConfig

    with pytest.raises(ValueError, match="safety_radius: expected a safety radius R_P > 0 m, found nan"):
        GuidanceConfig(safety_radius=float("nan"))
    with pytest.raises(ValueError, match="dt: expected dt < t_max"):
        SimulationConfig(dt=10, t_max=5)
    with pytest.raises(ValueError, match="ownship_velocity: expected a non-zero ownship speed"):
        Encounter((0, 0), (0, 0), (1, 1), (5, 5), (0, 0))
    with pytest.raises(ValueError, match=r"goal: expected 2 numbers, as ownship_position has, found 3"):
        Encounter((0, 0), (1, 0), (1, 1, 1), (5, 5), (0, 0))


@pytest.mark.slow
def test_several_obstacles_are_avoided_at_once(tmp_path):
    from pncag.experiments.reproduce import run_scenario

    # a second obstacle from the east, at the meeting point 40 s after the first: each is avoided in turn
    text = VALID + "\n[[obstacles]]\nposition = [14000.0, 10000.0]\nvelocity = [-100.0, 0.0]\n"
    sc = parse_scenario(text)
    assert len(sc.others) == 1 and sc.others[0] == ((14000.0, 10000.0), (-100.0, 0.0))
    res = run_scenario(sc)
    assert res.pair_min_separation.shape == (1, 2) and res.arrived[0]
    assert np.all(res.pair_min_separation >= 1000.0 * (1 - 1e-4)) and not res.pair_los.any()
    one = run_scenario(parse_scenario(VALID))
    assert res.accel_integral[0] >= one.accel_integral[0] and one.pair_min_separation is None
    # both at once from either side: no tangent clears the other cone; the fallback is counted
    both = run_scenario(parse_scenario(VALID + "\n[[obstacles]]\nposition = [10000.0, 10000.0]\n"
                                               "velocity = [-100.0, 0.0]\n"))
    assert both.multi_fallbacks[0] >= 1 and both.min_separation[0] > 0.9 * 1000.0
