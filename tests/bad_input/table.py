"""The bad-input table: one row per input, by command.

Each row gives the command line (``{d}`` stands for the test's folder), the files it reads (written into
that folder first), the expected exit code and a fragment of the expected message on standard error.
"""

from __future__ import annotations

from typing import NamedTuple
from pncag.scenarios.encounter_model import bundled_model

from .inputs import AC1, AC2, DAA, QUIT, TRACK_HEADER, TRACK_ROWS, one_aircraft, scenario, scn, second_aircraft, \
    track_cell, tracks


class Row(NamedTuple):
    id: str
    argv: tuple
    fragment: str
    files: dict = {}
    code: int = 2
    engine: bool = False  # the row compiles the batch engine
    slow: bool = False  # the row takes seconds (it starts BlueSky, a job or a timeout): left out of `make test-fast`


def R(id, argv, fragment, files=None, code=2, engine=False) -> Row:
    return Row(id, tuple(argv), fragment, files or {}, code, engine)


TOML = "{d}/bad.toml"
SIM = ["simulate", TOML]


def S(id, text, fragment) -> Row:
    """``pncag simulate`` on a scenario file; the fragment follows the file's name."""
    return R(f"simulate {id}", SIM, f"{TOML}: {fragment}", {"bad.toml": text})


REPRODUCE = [
    R("reproduce R_P puts the ownship inside the circle", ["reproduce", "--safety-radius", "1e5"],
      "ownship.position: expected a start outside the safety circle of the obstacle (range > safety_radius = 100000 m), "
      "found range 14142.1 m"),
    R("reproduce R_P of 1e9 m", ["reproduce", "--safety-radius", "1e9"],
      "--safety-radius: expected a safety radius R_P > 0 m of at most 1e+06 m, found 1e+09"),
    R("reproduce R_P just above the start range", ["reproduce", "--safety-radius", "14143"],
      "ownship.position: expected a start outside the safety circle"),
    R("reproduce R_P zero", ["reproduce", "--safety-radius", "0"], "--safety-radius: expected a safety radius R_P > 0 m, found 0"),
    R("reproduce R_P negative", ["reproduce", "--safety-radius=-5"], "--safety-radius: expected a safety radius R_P > 0 m, found -5"),
    R("reproduce R_P negative sci", ["reproduce", "--safety-radius", "-1e-9"],
      "--safety-radius: expected a safety radius R_P > 0 m, found -1e-09"),
    R("reproduce R_P nan", ["reproduce", "--safety-radius", "nan"], "--safety-radius: expected a finite number, found 'nan'"),
    R("reproduce R_P -inf", ["reproduce", "--safety-radius", "-inf"], "--safety-radius: expected a finite number, found '-inf'"),
    R("reproduce R_P text", ["reproduce", "--safety-radius", "1km"], "--safety-radius: expected a number, found '1km'"),
    R("reproduce R_P empty", ["reproduce", "--safety-radius", ""], "--safety-radius: expected a number, found ''"),
    R("reproduce R_P without a value", ["reproduce", "--safety-radius"], "--safety-radius: expected one argument"),
    R("reproduce dt unstable", ["reproduce", "--dt", "300"], "dt: expected a step of at most 1 s"),
    R("reproduce dt just above the bound", ["reproduce", "--dt", "1.5"], "dt: expected a step of at most 1 s"),
    R("reproduce dt runaway step count", ["reproduce", "--dt", "1e-9"],
      "dt: expected at most 1000000 steps of t_max = 600 s (dt >= 0.0006 s), found 1e-09 s"),
    R("reproduce dt zero", ["reproduce", "--dt", "0"], "--dt: expected a time step > 0 s, found 0"),
    R("reproduce dt negative", ["reproduce", "--dt", "-0.1"], "--dt: expected a time step > 0 s, found -0.1"),
    R("reproduce dt inf", ["reproduce", "--dt", "inf"], "--dt: expected a finite number, found 'inf'"),
    R("reproduce dt text", ["reproduce", "--dt", "fast"], "--dt: expected a number, found 'fast'"),
    R("reproduce N at the convergence bound", ["reproduce", "--N", "1"], "--N: expected a navigation constant N > 1"),
    R("reproduce N below one", ["reproduce", "--N", "0.5"], "--N: expected a navigation constant N > 1"),
    R("reproduce N negative", ["reproduce", "--N", "-3"], "--N: expected a navigation constant N > 1"),
    R("reproduce N nan", ["reproduce", "--N", "nan"], "--N: expected a finite number, found 'nan'"),
    R("reproduce K one", ["reproduce", "--K", "1"], "--K: expected a cost weight K in [0, 1)"),
    R("reproduce K negative", ["reproduce", "--K=-0.1"], "--K: expected a cost weight K in [0, 1)"),
    R("reproduce K above one", ["reproduce", "--K", "2"], "--K: expected a cost weight K in [0, 1)"),
    R("reproduce N and K", ["reproduce", "--N", "3", "--K", "0.5"], "not allowed with argument"),
    R("reproduce unknown option", ["reproduce", "--cases", "I"], "unrecognized arguments: --cases I"),
    R("reproduce out is a file", ["reproduce", "--out", "{d}/results.md"], "{d}/results.md"),
    R("reproduce out cannot be written", ["reproduce", "--out", "/proc/pncag-cannot-write-here"],
      "pncag: error: /proc/pncag-cannot-write-here"),
]

SIMULATE = [
    R("simulate missing file", ["simulate", "{d}/no/such.toml"], "expected a readable scenario file, found no such file"),
    R("simulate a folder", ["simulate", "{d}"], "expected a readable scenario file, found a directory"),
    R("simulate no file", ["simulate"], "the following arguments are required: FILE"),
    S("not TOML", "x = = 1\n", "expected valid TOML, found a syntax error: Invalid value (at line 1, column 5)"),
    S("binary", b"\x00\x01\x02\xff\xfe", "expected UTF-8 text, found an invalid byte at offset 3"),
    S("latin-1", 'name = "caf\xe9"\n'.encode("latin-1"), "expected UTF-8 text, found an invalid byte at offset 11"),
    S("empty file", "", "ownship: missing (a required table)"),
    S("no ownship", scenario(drop=("ownship",)), "ownship: missing (a required table)"),
    S("no obstacles", scenario(obstacles=0), "obstacles: missing (expected a list of obstacle tables, [[obstacles]])"),
    S("a second obstacle at the start", scenario(extra="[[obstacles]]\nposition = [0.0, 500.0]\nspeed = 100.0\n"
                                                  "heading_deg = 0.0\n"),
      "obstacles[1].position: expected a start outside the safety circle"),
    S("no obstacle", scenario(obstacles=0, top={"obstacles": "[]"}), "obstacles: expected at least 1 obstacle, found none"),
    S("unknown top key", scenario(top={"colour": '"red"'}), "colour: unknown key (expected one of: name, description,"),
    S("unknown ownship key", scenario(ownship={"altitude": "100.0"}), "ownship.altitude: unknown key (expected one of: position,"),
    S("unknown obstacle key", scenario(obstacle={"mass": "5.0"}), "obstacles[0].mass: unknown key"),
    S("unknown guidance key", scenario(guidance={"radius": "5.0"}), "guidance.radius: unknown key (expected one of: safety_radius,"),
    S("unknown navigation key", scenario(navigation={"laws": '"pn"'}), "navigation.laws: unknown key"),
    S("unknown simulation key", scenario(simulation={"steps": "5"}), "simulation.steps: unknown key (expected one of: dt, t_max)"),
    S("unknown table", scenario(sensor={"range": "5.0"}), "sensor: unknown key"),
    S("ownship a list of tables", "[[ownship]]\nposition = [0.0, 0.0]\n", "ownship: expected a table, found a list of 1 item"),
    S("obstacles a table", scenario(obstacles=0, extra="[obstacles]\nposition = [1.0, 1.0]\n"),
      "obstacles: expected a list of tables ([[obstacles]]), found a table"),
    S("guidance not a table", scenario(top={"guidance": "5"}), "guidance: expected a table, found 5"),
    S("simulation not a table", scenario(top={"simulation": '"fast"'}), "simulation: expected a table, found string 'fast'"),
    S("name a number", scenario(top={"name": "5"}), "name: expected a non-empty string, found 5"),
    S("name with a slash", scenario(top={"name": '"a/b"'}), "name: expected a name without '/'"),
    S("name dot dot", scenario(top={"name": '".."'}), "name: expected a name without '/'"),
    S("name empty", scenario(top={"name": '""'}), "name: expected a non-empty string, found string ''"),
    S("description a number", scenario(top={"description": "5"}), "description: expected a string, found 5"),
    S("position missing", scenario(drop=("ownship.position",)), "ownship.position: missing (expected a list of 2 or 3 numbers)"),
    S("goal missing", scenario(drop=("ownship.goal",)), "ownship.goal: missing (expected a list of 2 or 3 numbers)"),
    S("ownship without velocity", scenario(drop=("ownship.speed", "ownship.heading_deg")),
      "ownship.velocity: missing (expected velocity = [vx, vy], or speed and heading)"),
    S("speed without heading", scenario(drop=("ownship.heading_deg",)),
      "ownship.heading: missing (expected heading [rad] or heading_deg, with speed)"),
    S("velocity and speed", scenario(ownship={"velocity": "[0.0, 150.0]"}),
      "ownship.velocity: expected either velocity or speed and heading, found both"),
    S("heading and heading_deg", scenario(ownship={"heading": "1.0"}),
      "ownship.heading: expected one of heading (rad) or heading_deg, found both"),
    S("position of one element", scenario(ownship={"position": "[0.0]"}),
      "ownship.position: expected a list of 2 numbers [x, y] or 3 [x, y, z], found a list of 1 item"),
    S("position of four elements", scenario(ownship={"position": "[0.0, 0.0, 0.0, 0.0]"}),
      "ownship.position: expected a list of 2 numbers [x, y] or 3 [x, y, z], found a list of 4 items"),
    S("position a string", scenario(ownship={"position": '"0,0"'}), "ownship.position: expected a list of 2 numbers [x, y] or 3 [x, y, z], found string '0,0'"),
    S("position of strings", scenario(ownship={"position": '["a", "b"]'}), "ownship.position[0]: expected a number, found string 'a'"),
    S("position nested", scenario(ownship={"position": "[[0.0], [0.0]]"}), "ownship.position[0]: expected a number, found a list"),
    S("position nan", scenario(ownship={"position": "[nan, 0.0]"}), "ownship.position[0]: expected a finite number, found nan"),
    S("position inf", scenario(ownship={"position": "[inf, 0.0]"}), "ownship.position[0]: expected a finite number, found inf"),
    S("position 1e300", scenario(ownship={"position": "[1e300, 0.0]"}),
      "ownship.position: expected coordinates within 1e+07 m of the origin, found 1e+300 m"),
    S("goal nan", scenario(ownship={"goal": "[0.0, nan]"}), "ownship.goal[1]: expected a finite number, found nan"),
    S("goal at the start", scenario(ownship={"goal": "[0.0, 0.0]"}),
      "ownship.goal: expected a goal more than goal_tolerance = 50 m from the start, found 0 m"),
    S("goal within the tolerance", scenario(ownship={"goal": "[0.0, 10.0]"}),
      "ownship.goal: expected a goal more than goal_tolerance = 50 m from the start, found 10 m"),
    S("goal beyond the bound", scenario(ownship={"goal": "[0.0, 1e12]"}),
      "ownship.goal: expected coordinates within 1e+07 m of the origin"),
    S("speed zero", scenario(ownship={"speed": "0.0"}), "ownship.speed: expected a non-zero ownship speed, found 0"),
    S("speed negative", scenario(ownship={"speed": "-150.0"}), "ownship.speed: expected a speed >= 0, found -150.0"),
    S("speed nan", scenario(ownship={"speed": "nan"}), "ownship.speed: expected a finite number, found nan"),
    S("speed inf", scenario(ownship={"speed": "inf"}), "ownship.speed: expected a finite number, found inf"),
    S("speed 1e300", scenario(ownship={"speed": "1e300"}), "ownship.speed: expected a speed of at most 1000 m/s, found 1e+300 m/s"),
    S("speed 5000", scenario(ownship={"speed": "5000.0"}), "ownship.speed: expected a speed of at most 1000 m/s, found 5000 m/s"),
    S("speed a string", scenario(ownship={"speed": '"fast"'}), "ownship.speed: expected a number, found string 'fast'"),
    S("speed a boolean", scenario(ownship={"speed": "true"}), "ownship.speed: expected a number, found boolean true"),
    S("heading nan", scenario(ownship={"heading_deg": "nan"}), "ownship.heading_deg: expected a finite number, found nan"),
    S("heading a string", scenario(ownship={"heading_deg": '"north"'}), "ownship.heading_deg: expected a number, found string 'north'"),
    S("heading beyond a turn", scenario(ownship={"heading_deg": "1e30"}),
      "ownship.heading_deg: expected an angle in [-360, 360] deg, found 1e+30"),
    S("heading in radians beyond a turn", scenario(ownship={"heading": "7.0"}, drop=("ownship.heading_deg",)),
      "ownship.heading: expected an angle in [-2 pi, 2 pi] rad, found 7.0"),
    S("velocity zero", scenario(ownship={"velocity": "[0.0, 0.0]"}, drop=("ownship.speed", "ownship.heading_deg")),
      "ownship.velocity: expected a non-zero ownship speed, found 0"),
    S("velocity nan", scenario(ownship={"velocity": "[nan, 1.0]"}, drop=("ownship.speed", "ownship.heading_deg")),
      "ownship.velocity[0]: expected a finite number, found nan"),
    S("obstacle position missing", scenario(drop=("obstacles.position",)),
      "obstacles[0].position: missing (expected a list of 2 or 3 numbers)"),
    S("obstacle at the ownship", scenario(obstacle={"position": "[0.0, 0.0]"}),
      "ownship.position: expected a start outside the safety circle of the obstacle (range > safety_radius = 1000 m), found range 0 m"),
    S("obstacle within R_P", scenario(obstacle={"position": "[500.0, 0.0]"}),
      "ownship.position: expected a start outside the safety circle of the obstacle (range > safety_radius = 1000 m), found range 500 m"),
    S("obstacle speed negative", scenario(obstacle={"speed": "-1.0"}), "obstacles[0].speed: expected a speed >= 0, found -1.0"),
    S("obstacle speed 1e300", scenario(obstacle={"speed": "1e300"}), "obstacles[0].speed: expected a speed of at most 1000 m/s"),
    S("obstacle speed nan", scenario(obstacle={"speed": "nan"}), "obstacles[0].speed: expected a finite number, found nan"),
    S("obstacle without velocity", scenario(drop=("obstacles.speed", "obstacles.heading_deg")),
      "obstacles[0].velocity: missing (expected velocity = [vx, vy], or speed and heading)"),
    S("obstacle beyond the bound", scenario(obstacle={"position": "[1e12, 0.0]"}),
      "obstacles[0].position: expected coordinates within 1e+07 m of the origin, found 1e+12 m"),
    S("R_P zero", scenario(guidance={"safety_radius": "0.0"}), "guidance.safety_radius: expected a safety radius R_P > 0 m, found 0.0"),
    S("R_P negative", scenario(guidance={"safety_radius": "-5.0"}), "guidance.safety_radius: expected a safety radius R_P > 0 m, found -5.0"),
    S("R_P nan", scenario(guidance={"safety_radius": "nan"}), "guidance.safety_radius: expected a finite number, found nan"),
    S("R_P a string", scenario(guidance={"safety_radius": '"1 km"'}), "guidance.safety_radius: expected a number, found string '1 km'"),
    S("R_P puts the ownship inside the circle", scenario(guidance={"safety_radius": "1e6"}),
      "ownship.position: expected a start outside the safety circle of the obstacle (range > safety_radius = 1e+06 m)"),
    S("N one", scenario(guidance={"nav_constant": "1.0"}), "guidance.nav_constant: expected N > 1 (convergence condition, eq. (10)), found 1.0"),
    S("N nan", scenario(guidance={"nav_constant": "nan"}), "guidance.nav_constant: expected a finite number, found nan"),
    S("N a string", scenario(guidance={"nav_constant": '"three"'}), "guidance.nav_constant: expected a number, found string 'three'"),
    S("K one", scenario(guidance={"weight_K": "1.0"}), "guidance.weight_K: expected a cost weight K in [0, 1) (eqs. (19), (33)), found 1.0"),
    S("K negative", scenario(guidance={"weight_K": "-0.5"}), "guidance.weight_K: expected a cost weight K in [0, 1)"),
    S("K nan", scenario(guidance={"weight_K": "nan"}), "guidance.weight_K: expected a finite number, found nan"),
    S("N and K", scenario(guidance={"nav_constant": "3.0", "weight_K": "0.5"}),
      "guidance.nav_constant: expected one of nav_constant (N) or weight_K (K), found both"),
    S("accel limit zero", scenario(guidance={"accel_limit": "0.0"}),
      "guidance.accel_limit: expected an acceleration limit > 0 m/s^2 (omit it for none), found 0.0"),
    S("accel limit negative", scenario(guidance={"accel_limit": "-1.0"}), "guidance.accel_limit: expected an acceleration limit > 0 m/s^2"),
    S("accel limit nan", scenario(guidance={"accel_limit": "nan"}), "guidance.accel_limit: expected a finite number, found nan"),
    S("law unknown", scenario(navigation={"law": '"lqr"'}), "navigation.law: expected one of 'pursuit', 'pn', found string 'lqr'"),
    S("law a number", scenario(navigation={"law": "5"}), "navigation.law: expected one of 'pursuit', 'pn', found 5"),
    S("navigation gain negative", scenario(navigation={"gain": "-1.0"}), "navigation.gain: expected a number > 0, found -1.0"),
    S("navigation gain nan", scenario(navigation={"gain": "nan"}), "navigation.gain: expected a finite number, found nan"),
    S("turn rate zero", scenario(navigation={"max_turn_rate_deg": "0.0"}), "navigation.max_turn_rate_deg: expected a turn rate > 0, found 0.0"),
    S("turn rate twice", scenario(navigation={"max_turn_rate_deg": "3.0", "max_turn_rate": "0.05"}),
      "navigation.max_turn_rate: expected one of max_turn_rate (rad) or max_turn_rate_deg, found both"),
    S("goal tolerance negative", scenario(navigation={"goal_tolerance": "-1.0"}), "navigation.goal_tolerance: expected a number > 0, found -1.0"),
    S("goal tolerance beyond the goal", scenario(navigation={"goal_tolerance": "1e6"}),
      "ownship.goal: expected a goal more than goal_tolerance = 1e+06 m from the start, found 20000 m"),
    S("dt zero", scenario(simulation={"dt": "0.0"}), "simulation.dt: expected a time > 0 s, found 0.0"),
    S("dt negative", scenario(simulation={"dt": "-0.1"}), "simulation.dt: expected a time > 0 s, found -0.1"),
    S("dt nan", scenario(simulation={"dt": "nan"}), "simulation.dt: expected a finite number, found nan"),
    S("dt a string", scenario(simulation={"dt": '"0.1"'}), "simulation.dt: expected a number, found string '0.1'"),
    S("dt runaway step count", scenario(simulation={"dt": "1e-9"}),
      "simulation.dt: expected at most 1000000 steps of t_max = 600 s (dt >= 0.0006 s), found 1e-09 s, 6e+11 steps"),
    S("dt unstable", scenario(simulation={"dt": "5.0"}), "simulation.dt: expected a step of at most 1 s"),
    S("t_max zero", scenario(simulation={"t_max": "0.0"}), "simulation.t_max: expected a time > 0 s, found 0.0"),
    S("t_max negative", scenario(simulation={"t_max": "-1.0"}), "simulation.t_max: expected a time > 0 s, found -1.0"),
    S("t_max inf", scenario(simulation={"t_max": "inf"}), "simulation.t_max: expected a finite number, found inf"),
    S("t_max beyond the step count", scenario(simulation={"t_max": "1e12"}),
      "simulation.t_max: expected at most 1e+06 s (1000000 steps of the largest step, 1 s), found 1e+12 s"),
    R("simulate two files", ["simulate", TOML, TOML], "unrecognized arguments", {"bad.toml": scenario()}),
    # 3-D scenarios
    S("3-D goal with a 2-D start", scenario(ownship={"goal": "[0.0, 20000.0, 100.0]"}),
      "ownship.goal: expected a list of 2 numbers, as ownship.position has, found a list of 3 items"),
    S("3-D obstacle in a 2-D file", scenario(obstacle={"position": "[-4700.0, 14700.0, 0.0]"}),
      "obstacles[0].position: expected a list of 2 numbers, as ownship.position has, found a list of 3 items"),
    S("vertical speed in a 2-D file", scenario(obstacle={"vertical_speed": "3.0"}),
      "obstacles[0].vertical_speed: expected none in a 2-D scenario (positions of 2 numbers), found one"),
    S("vertical speed with a velocity", scenario(
        ownship={"position": "[0.0, 0.0, 0.0]", "goal": "[0.0, 20000.0, 0.0]", "velocity": "[0.0, 150.0, 0.0]",
                 "vertical_speed": "2.0"}, obstacle={"position": "[-4700.0, 14700.0, 0.0]"},
        drop=("ownship.speed", "ownship.heading_deg")),
      "ownship.vertical_speed: expected it with speed and heading, not with velocity"),
    S("vertical speed nan", scenario(
        ownship={"position": "[0.0, 0.0, 0.0]", "goal": "[0.0, 20000.0, 0.0]", "vertical_speed": "nan"},
        obstacle={"position": "[-4700.0, 14700.0, 0.0]"}), "ownship.vertical_speed: expected a finite number, found nan"),
    S("a cylinder in a 2-D file", scenario(guidance={"vertical_half_height": "150.0"}),
      "guidance.vertical_half_height: expected none in a 2-D scenario (a cylinder is 3-D"),
    S("half-height zero", scenario(guidance={"vertical_half_height": "0.0"}),
      "guidance.vertical_half_height: expected a half-height H_P > 0 m (omit it for a sphere of safety_radius), found 0.0"),
    S("start inside the cylinder", scenario(
        ownship={"position": "[0.0, 0.0, 0.0]", "goal": "[0.0, 20000.0, 0.0]"},
        obstacle={"position": "[500.0, 0.0, 100.0]"}, guidance={"vertical_half_height": "150.0"}),
      "ownship.position: expected a start outside the protection cylinder of the obstacle (horizontal range > "
      "safety_radius = 1000 m or vertical separation > vertical_half_height = 150 m), found 500 m horizontally and "
      "100 m vertically"),
    S("start inside the sphere", scenario(
        ownship={"position": "[0.0, 0.0, 0.0]", "goal": "[0.0, 20000.0, 0.0]"},
        obstacle={"position": "[500.0, 0.0, 600.0]"}),
      "ownship.position: expected a start outside the safety sphere of the obstacle (range > safety_radius = "
      "1000 m), found range 781.025 m"),
    S("detection range zero", scenario(guidance={"detection_range": "0.0"}),
      "guidance.detection_range: expected a range > 0 m (omit it for any), found 0.0"),
    S("look-ahead negative", scenario(guidance={"look_ahead": "-60.0"}),
      "guidance.look_ahead: expected a time > 0 s (omit it for any), found -60.0"),
    R("simulate daa unknown unit", ["simulate", "{d}/enc.daa"],
      "{d}/enc.daa: line 3, column 'gs': expected a unit among [knot], [knots], [kn], [kts], [fpm], [ft/min], [m/s], "
      "[mps], found [mph]", {"enc.daa": DAA.replace("[knot]", "[mph]")}),
    R("simulate daa text in a number", ["simulate", "{d}/enc.daa"],
      "{d}/enc.daa: line 5, column 'alt': expected a number, found 'FL102'", {"enc.daa": DAA.replace("10200", "FL102")}),
    R("simulate daa missing column", ["simulate", "{d}/enc.daa"],
      "{d}/enc.daa: line 2: expected the columns time, found name, lat, lon, alt, trk, gs, vs",
      {"enc.daa": DAA.replace(", time", "").replace(", [s]", "")}),
    R("simulate daa short line", ["simulate", "{d}/enc.daa"],
      "{d}/enc.daa: line 6: expected 8 columns (name, lat, lon, alt, trk, gs, vs, time), found 6",
      {"enc.daa": DAA.replace("own, 37.0, -75.9566, 10000, 90, 250, 0, 30", "own, 37.0, -75.9566, 10000, 90, 250")}),
    R("simulate daa no intruder", ["simulate", "{d}/enc.daa"],
      "{d}/enc.daa: expected an ownship and at least one intruder (two names), found 1: own",
      {"enc.daa": DAA.replace("intr,", "own,").replace("own, 37.0, -75.875", "own, 37.0, -75.875")}),
    R("simulate daa binary", ["simulate", "{d}/enc.daa"], "{d}/enc.daa: expected text, found an invalid byte at offset 0",
      {"enc.daa": b"\xff\xfe\x00daa"}),
    R("simulate daa half-height zero", ["simulate", "{d}/enc.daa", "--vertical-half-height", "0"],
      "--half-height: expected a half-height H_P > 0 m, found 0", {"enc.daa": DAA}),
    R("simulate daa look-ahead negative", ["simulate", "{d}/enc.daa", "--look-ahead=-5"],
      "--look-ahead: expected a time > 0 s (inf for any), found -5", {"enc.daa": DAA}),
    R("simulate daa altitude 1e12 ft", ["simulate", "{d}/enc.daa"],
      "{d}/enc.daa: line 5, column 'alt': expected an altitude in [-1,000, 30,000] m, found '1e12'",
      {"enc.daa": DAA.replace("10200", "1e12")}),
    R("simulate daa time 1e308", ["simulate", "{d}/enc.daa"],
      "{d}/enc.daa: line 7, column 'time': expected a time within 1e9 s, found '1e308'",
      {"enc.daa": DAA.replace("9950, 270, 250, -500, 30", "9950, 270, 250, -500, 1e308")}),
    R("simulate daa a day apart", ["simulate", "{d}/enc.daa"],
      "{d}/enc.daa: column 'time': expected the states within 86,400 s of each other, found 100000 s",
      {"enc.daa": DAA.replace("9950, 270, 250, -500, 30", "9950, 270, 250, -500, 100000")}),
    R("simulate daa position 1e308 m", ["simulate", "{d}/enc.daa"],
      "{d}/enc.daa: line 4, column 'sx': expected a position within 10,000 km, found '1e308'",
      {"enc.daa": "NAME, sx, sy, sz, vx, vy, vz, time\n[none], [m], [m], [m], [m/s], [m/s], [m/s], [s]\n"
                  "own, 0, 0, 3000, 100, 0, 0, 0\nintr, 1e308, 0, 3000, -100, 0, 0, 0\n"}),
    R("simulate daa name with a NUL", ["simulate", "{d}/enc.daa"],
      "{d}/enc.daa: line 5, column 'name': expected a name of at most 64 printable characters without '/'",
      {"enc.daa": DAA.replace("intr,", "in\x00tr,")}),
    R("simulate daa name with a slash", ["simulate", "{d}/enc.daa"],
      "{d}/enc.daa: line 5, column 'name': expected a name of at most 64 printable characters without '/' (it names "
      "the output files), found 'a/b'", {"enc.daa": DAA.replace("intr,", "a/b,")}),
    R("simulate daa name of 300 characters", ["simulate", "{d}/enc.daa"],
      "column 'name': expected a name of at most 64 printable characters without '/' (it names the output files), "
      "found '" + "x" * 40 + "' (300 characters)", {"enc.daa": DAA.replace("intr,", "x" * 300 + ",")}),
    R("simulate daa safety radius 1e308", ["simulate", "{d}/enc.daa", "--safety-radius", "1e308"],
      "--safety-radius: expected a safety radius R_P > 0 m of at most 1e+06 m, found 1e+308", {"enc.daa": DAA}),
    R("compare daa position 1e308 m", ["compare", "--daa", "{d}/enc.daa"],
      "{d}/enc.daa: line 4, column 'sx': expected a position within 10,000 km, found '1e308'",
      {"enc.daa": "NAME, sx, sy, sz, vx, vy, vz, time\n[none], [m], [m], [m], [m/s], [m/s], [m/s], [s]\n"
                  "own, 0, 0, 3000, 100, 0, 0, 0\nintr, 1e308, 0, 3000, -100, 0, 0, 0\n"}),
    R("simulate toml with a daa option", ["simulate", TOML, "--detection-range", "5000"],
      "--detection-range: expected it with a .daa file only", {"bad.toml": scenario()}),
    R("simulate toml with a method", ["simulate", TOML, "--method", "daidalus"],
      "--method: expected it with a .daa file only", {"bad.toml": scenario()}),
    R("simulate daa with an unknown method", ["simulate", "{d}/enc.daa", "--method", "tcas"],
      "--method: expected one of", {"enc.daa": DAA}),
    S("avoidance plane unknown", scenario(guidance={"avoidance_plane": '"diagonal"'}),
      "guidance.avoidance_plane: expected one of 'any', 'horizontal', 'vertical', found string 'diagonal'"),
    S("avoidance plane in 2-D", scenario(guidance={"avoidance_plane": '"vertical"'}),
      "guidance.avoidance_plane: expected none in a 2-D scenario"),
    S("vertical plane with K", scenario(ownship={"position": "[0.0, 0.0, 3000.0]", "goal": "[0.0, 20000.0, 3000.0]"},
                                        obstacle={"position": "[-4700.0, 14700.0, 3000.0]"},
                                        guidance={"avoidance_plane": '"vertical"', "weight_K": "0.5"}),
      "guidance.weight_K: expected none with avoidance_plane = 'vertical' (eqs. (33)-(34) are the planar law's"),
]

OPTIMAL_N = [
    R("optimal-n R_P puts the ownship inside the circle", ["optimal-n", "--case", "I", "--safety-radius", "1e5"],
      "ownship.position: expected a start outside the safety circle"),
    R("optimal-n R_P zero", ["optimal-n", "--case", "I", "--safety-radius", "0"], "--safety-radius: expected a safety radius R_P > 0 m"),
    R("optimal-n R_P nan", ["optimal-n", "--case", "I", "--safety-radius", "nan"], "--safety-radius: expected a finite number"),
    R("optimal-n unknown case", ["optimal-n", "--case", "IV"], "invalid choice: 'IV'"),
    R("optimal-n lower-case case", ["optimal-n", "--case", "i"], "invalid choice: 'i'"),
    R("optimal-n neither case nor file", ["optimal-n"], "one of the arguments --case FILE.toml is required"),
    R("optimal-n case and file", ["optimal-n", "--case", "I", TOML], "not allowed with argument", {"bad.toml": scenario()}),
    R("optimal-n K one", ["optimal-n", "--case", "II", "--K", "1"], "--K: expected a cost weight K in [0, 1)"),
    R("optimal-n K negative", ["optimal-n", "--case", "II", "--K=-1"], "--K: expected a cost weight K in [0, 1)"),
    R("optimal-n K nan", ["optimal-n", "--case", "II", "--K", "nan"], "--K: expected a finite number, found 'nan'"),
    R("optimal-n K text", ["optimal-n", "--case", "II", "--K", "half"], "--K: expected a number, found 'half'"),
    R("optimal-n missing file", ["optimal-n", "{d}/none.toml"], "expected a readable scenario file, found no such file"),
    R("optimal-n bad file", ["optimal-n", TOML], f"{TOML}: guidance.weight_K: expected a cost weight K in [0, 1)",
      {"bad.toml": scenario(guidance={"weight_K": "1.5"})}),
    R("optimal-n file and R_P inside", ["optimal-n", TOML, "--safety-radius", "1e6"],
      "ownship.position: expected a start outside the safety circle", {"bad.toml": scenario()}),
]

BATCH = [
    R("batch 1e12 encounters", ["batch", "--n", "1000000000000", "--seed", "1"],
      "1000000000000 generated encounters: expected a memory estimate within 80 % of the"),
    R("batch R_P beyond the generator", ["batch", "--n", "10", "--seed", "1", "--safety-radius", "1e5"],
      "--safety-radius: expected R_P below 30 km"),
    R("batch R_P the redraws cannot meet", ["batch", "--n", "10", "--seed", "1", "--safety-radius", "25000"],
      "after 100 redraws"),
    R("batch R_P zero", ["batch", "--n", "10", "--seed", "1", "--safety-radius", "0"], "--safety-radius: expected a safety radius R_P > 0 m"),
    R("batch R_P nan", ["batch", "--n", "10", "--seed", "1", "--safety-radius", "nan"], "--safety-radius: expected a finite number"),
    R("batch negative seed", ["batch", "--n", "10", "--seed", "-1"], "--seed: expected a seed, a whole number >= 0, found -1"),
    R("batch seed text", ["batch", "--n", "10", "--seed", "x"], "--seed: invalid int value: 'x'"),
    R("batch no seed", ["batch", "--n", "10"], "the following arguments are required: --seed"),
    R("batch no n", ["batch", "--seed", "1"], "the following arguments are required: --n"),
    R("batch n zero", ["batch", "--n", "0", "--seed", "1"], "--n: expected a whole number of encounters >= 1, found 0"),
    R("batch n negative", ["batch", "--n", "-5", "--seed", "1"], "--n: expected a whole number of encounters >= 1, found -5"),
    R("batch n not whole", ["batch", "--n", "1.5", "--seed", "1"], "invalid int value: '1.5'"),
    R("batch unknown set", ["batch", "--n", "10", "--seed", "1", "--set", "all"], "invalid choice: 'all'"),
    R("batch N one", ["batch", "--n", "10", "--seed", "1", "--N", "1"], "--N: expected a navigation constant N > 1"),
    R("batch K one", ["batch", "--n", "10", "--seed", "1", "--K", "1"], "--K: expected a cost weight K in [0, 1)"),
    R("batch N and K", ["batch", "--n", "10", "--seed", "1", "--N", "3", "--K", "0.5"], "not allowed with argument"),
    R("batch out not parquet", ["batch", "--n", "10", "--seed", "1", "--out", "{d}/x.csv"], "--out: expected a file name ending in .parquet"),
    R("batch out exists", ["batch", "--n", "10", "--seed", "1", "--out", "{d}/old.parquet"],
      "--out: {d}/old.parquet exists; expected a new file, or --force to overwrite it", {"old.parquet": "earlier\n"}),
    R("batch out in no folder", ["batch", "--n", "10", "--seed", "1", "--out", "{d}/no/x.parquet"],
      "--out: expected an existing folder for {d}/no/x.parquet, found no folder {d}/no"),
]

BENCH = [
    R("bench 1e12 encounters", ["bench", "--n", "1000000000000"], "1000000000000 generated encounters: expected a memory estimate within 80 % of the"),
    R("bench too few", ["bench", "--n", "5"], "--n: expected at least 20 encounters"),
    R("bench zero", ["bench", "--n", "0"], "--n: expected at least 20 encounters, found 0"),
    R("bench negative", ["bench", "--n", "-100"], "--n: expected at least 20 encounters, found -100"),
    R("bench text", ["bench", "--n", "many"], "--n: invalid int value: 'many'"),
    R("bench unknown option", ["bench", "--seed", "1"], "unrecognized arguments: --seed 1"),
]

CSV = "{d}/tracks.csv"
CMP = ["compare", "--n", "2", "--methods", "pncag"]


def T(id, text, fragment, name="tracks.csv", extra=()) -> Row:
    """``pncag compare`` on a track file; the fragment follows the file's name."""
    path = "{d}/" + name
    return R(f"compare tracks {id}", [*CMP, "--tracks", path, *extra], f"{path}: {fragment}", {name: text})


COMPARE = [
    R("compare 1e12 encounters", ["compare", "--n", "1000000000000", "--methods", "none,pncag"],
      "1000000000000 generated encounters: expected a memory estimate within 80 % of the"),
    R("compare R_P beyond the generator", ["compare", "--n", "10", "--methods", "pncag", "--safety-radius", "1e5"],
      "safety_radius: expected R_P below 30 km"),
    R("compare n zero", ["compare", "--n", "0"], "--n: expected a whole number of encounters >= 1, found 0"),
    R("compare n text", ["compare", "--n", "ten"], "--n: invalid int value: 'ten'"),
    R("compare no methods", ["compare", "--methods", ""], "--methods: expected names among"),
    R("compare only commas", ["compare", "--methods", ",,"], "--methods: expected names among"),
    R("compare unknown method", ["compare", "--methods", "pncag,rvo"], "found 'rvo'"),
    R("compare module:Class not a policy", ["compare", "--methods", "os:path"], "to name a subclass of pncag.policies.Policy"),
    R("compare module that does not exist", ["compare", "--methods", "no_such_module_x:Policy"], "no_such_module_x"),
    R("compare a user's method that commands NaN", ["compare", "--n", "2", "--methods", "tests.policies.turn_right:Broken"],
      "Broken: expected a finite command, found [nan, nan] for encounter 0 at t = "),
    R("compare negative seed", ["compare", "--n", "10", "--seed", "-1"], "--seed: expected a seed, a whole number >= 0"),
    R("compare per-track zero", ["compare", "--per-track", "0"], "--per-track: expected a whole number of encounters >= 1"),
    R("compare per-track beyond the limit", ["compare", "--per-track", "5000"],
      "--per-track: expected at most 1000 encounters (each is flown by the NumPy loop once per method"),
    R("compare per-track 1e9", ["compare", "--per-track", "1000000000"], "--per-track: expected at most 1000 encounters"),
    R("compare max-gap zero", ["compare", "--max-gap", "0"], "--max-gap: expected a time > 0 s, found 0"),
    R("compare max-gap nan", ["compare", "--max-gap", "nan"], "--max-gap: expected a finite number, found 'nan'"),
    R("compare accel-limit zero", ["compare", "--accel-limit", "0"], "--accel-limit: expected an acceleration > 0 m/s^2"),
    R("compare accel-limit negative", ["compare", "--accel-limit", "-9.8"], "--accel-limit: expected an acceleration > 0 m/s^2"),
    R("compare a method of the sampled engine only", ["compare", "--methods", "pncag,pncag-margin"],
      "--methods: pncag compare cannot fly 'pncag-margin' (it flies on loop; pncag-margin flies on sampled, in pncag "
      "campaign); pncag compare flies: none, pncag"),
    R("compare unknown set", ["compare", "--set", "bogus"], "invalid choice: 'bogus'"),
    R("compare K nan", ["compare", "--K", "nan"], "--K: expected a finite number, found 'nan'"),
    R("compare K one", ["compare", "--K", "1"], "--K: expected a cost weight K in [0, 1)"),
    R("compare N one", ["compare", "--N", "1"], "--N: expected a navigation constant N > 1"),
    R("compare unknown time unit", ["compare", "--time-unit", "h"], "--time-unit: invalid choice: 'h'"),
    R("compare tracks missing", ["compare", "--tracks", "{d}/no/such.csv"], "--tracks: expected an ADS-B track file"),
    R("compare tracks a folder", ["compare", "--tracks", "{d}"], "--tracks: expected an ADS-B track file"),
    R("compare daa missing", ["compare", "--daa", "{d}/none.daa"],
      "--daa: expected a DAIDALUS encounter file (.daa), found no such file {d}/none.daa"),
    R("compare daa malformed", [*CMP, "--daa", "{d}/enc.daa"],
      "{d}/enc.daa: line 5, column 'alt': expected a number, found 'FL102'", {"enc.daa": DAA.replace("10200", "FL102")}),
    R("compare out is a file", ["compare", "--out", "{d}/results.md"], "--out: expected a folder, found a file {d}/results.md"),
    T("empty", "", "cannot be read as a table (No columns to parse from file)"),
    T("header only", TRACK_HEADER + "\n", "expected at least 2 position reports, found an empty table"),
    T("without latitude", tracks([",".join(r.split(",")[:2] + r.split(",")[3:]) for r in TRACK_ROWS], "timestamp,icao24,longitude"),
      "column 'latitude' is missing: expected the columns timestamp, icao24, latitude, longitude, found timestamp, icao24, longitude"),
    T("renamed timestamp", tracks(header="time,icao24,latitude,longitude"),
      "column 'timestamp' is missing: expected the columns timestamp, icao24, latitude, longitude, found time,"),
    T("semicolons", tracks([r.replace(",", ";") for r in TRACK_ROWS], TRACK_HEADER.replace(",", ";")),
      "column 'timestamp' is missing: expected the columns timestamp, icao24, latitude, longitude, found timestamp;icao24"),
    T("bad timestamp", track_cell(3, 0, "yesterday"), "row 4, column 'timestamp': expected a date and time, found 'yesterday'"),
    T("empty timestamp", track_cell(3, 0, ""), "row 4, column 'timestamp': expected a value, found an empty cell"),
    T("empty icao24", track_cell(3, 1, ""), "row 4, column 'icao24': expected a value, found an empty cell"),
    T("latitude 95", track_cell(5, 2, "95.0"), "row 6, column 'latitude': expected degrees in [-90, 90], found 95.0"),
    T("latitude text", track_cell(5, 2, "north"), "row 6, column 'latitude': expected degrees in [-90, 90], found 'north'"),
    T("latitude nan", track_cell(5, 2, "nan"), "row 6, column 'latitude': expected a value, found an empty cell"),
    T("latitude inf", track_cell(5, 2, "inf"), "row 6, column 'latitude': expected degrees in [-90, 90], found inf"),
    T("longitude 200", track_cell(5, 3, "200.0"), "row 6, column 'longitude': expected degrees in [-180, 180], found 200.0"),
    T("longitude -181", track_cell(5, 3, "-181.0"), "row 6, column 'longitude': expected degrees in [-180, 180], found -181.0"),
    T("duplicate report", tracks(TRACK_ROWS[:10] + [TRACK_ROWS[9]] + TRACK_ROWS[10:]),
      "row 11, column 'timestamp': expected one report per time along the track of a00000, found 2020-09-09 22:01:30+00:00, "
      "a duplicate of row 10"),
    T("contradiction", tracks(TRACK_ROWS[:10] + [TRACK_ROWS[9].replace("37.0090", "37.5000")] + TRACK_ROWS[10:]),
      "row 11, column 'timestamp': expected one report per time along the track of a00000, found 2020-09-09 22:01:30+00:00, "
      "a contradiction of (another position at the same time) row 10"),
    T("gap", tracks(TRACK_ROWS[:20] + TRACK_ROWS[30:]),
      "row 21, column 'timestamp': expected at most 60 s after the previous report of a00000 (or split the tracks at gaps"),
    T("gap above --max-gap", tracks(), "row 2, column 'timestamp': expected at most 5 s after the previous report",
      extra=("--max-gap", "5")),
    T("teleport", track_cell(30, 2, "40.0"),
      "row 31, column 'latitude': expected a position within 10000 m/s of the previous report of a00000 (row 30), "
      "found 32966 m/s over 10 s"),
    T("one report per aircraft", tracks([TRACK_ROWS[0], TRACK_ROWS[60]]), "expected at least one track of 2 or more reports, found none"),
    T("tracks too short", tracks(TRACK_ROWS[:5] + TRACK_ROWS[60:65]),
      "tracks: expected at least one track of 120 s or more (90 s before the encounter and 30 s after), found none among "
      "2 tracks (the longest lasts 40 s)"),
    T("binary", b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR" * 10, "cannot be read as a table ('utf-8' codec can't decode byte 0x89"),
    T("ragged row", tracks(TRACK_ROWS[:3] + [TRACK_ROWS[3] + ",1,2,3"] + TRACK_ROWS[4:]),
      "cannot be read as a table (Error tokenizing data. C error: Expected 4 fields in line 5, saw 7"),
    T("short row", tracks(TRACK_ROWS[:3] + ["2020-09-09 22:00:30,a00000"] + TRACK_ROWS[4:]),
      "row 4, column 'latitude': expected a value, found an empty cell"),
    T("unknown suffix", tracks(), "expected a .csv, .parquet, .json or .jsonl file (optionally .gz), found 'tracks.txt'",
      name="tracks.txt"),
    T("JSON that is not", "{ not json", "cannot be read as a table", name="tracks.json"),
    T("Parquet that is not", "PAR1 not parquet", "cannot be read as a table", name="tracks.parquet"),
    T("epoch milliseconds read as seconds", one_aircraft(lambda k: 1599688800000 + 10000 * k),
      "row 1, column 'timestamp': expected a date from 1970 to 2100, read as epoch seconds (--time-unit), found 1599688800000, which is", extra=("--time-unit", "s")),
]

SCN = "{d}/bad.scn"


def B(id, text, fragment, extra=()) -> Row:
    """``pncag bluesky`` on a scenario file; the fragment follows the file's name."""
    return R(f"bluesky {id}", ["bluesky", SCN, *extra], f"{SCN}: {fragment}", {"bad.scn": text})


BLUESKY = [
    R("bluesky missing file", ["bluesky", "{d}/none.scn"], "{d}/none.scn: expected a BlueSky scenario file, found no such file"),
    R("bluesky no file", ["bluesky"], "the following arguments are required: SCENARIO.scn"),
    R("bluesky unknown reso", ["bluesky", SCN, "--reso", "orca"],
      "--reso: expected one of OFF, PNCAG, PNCAGROBUST, PNCAG3D, MVP (BlueSky's names of the methods none, pncag, "
      "pncag-robust, pncag-3d, mvp), "
      "found 'ORCA'", {"bad.scn": scn(AC1, AC2, QUIT)}),
    R("bluesky a method BlueSky has not", ["bluesky", SCN, "--method", "vo"],
      "--method: pncag bluesky cannot fly 'vo'", {"bad.scn": scn(AC1, AC2, QUIT)}),
    R("bluesky method and reso", ["bluesky", SCN, "--method", "pncag", "--reso", "MVP"],
      "argument --reso: not allowed with argument --method", {"bad.scn": scn(AC1, AC2, QUIT)}),
    R("bluesky negative duration", ["bluesky", SCN, "--duration", "-5"], "--duration: expected a time > 0 s, found -5",
      {"bad.scn": scn(AC1, AC2, QUIT)}),
    R("bluesky zero duration", ["bluesky", SCN, "--duration", "0"], "--duration: expected a time > 0 s, found 0",
      {"bad.scn": scn(AC1, AC2, QUIT)}),
    R("bluesky nan duration", ["bluesky", SCN, "--duration", "nan"], "--duration: expected a finite number, found 'nan'",
      {"bad.scn": scn(AC1, AC2, QUIT)}),
    R("bluesky duration 1e308", ["bluesky", SCN, "--duration", "1e308"],
      "--duration: expected at most 86,400 s (a day of simulated time), found 1e+308", {"bad.scn": scn(AC1, AC2, QUIT)}),
    R("bluesky pairs exist", ["bluesky", SCN, "--pairs", "{d}/results.md"],
      "--pairs: {d}/results.md exists; expected a new file, or --force to overwrite it", {"bad.scn": scn(AC1, AC2, QUIT)}),
    R("bluesky pairs a device", ["bluesky", SCN, "--pairs", "/dev/full", "--force"],
      "--pairs: expected a regular file, found /dev/full, which is not one (a device?)", {"bad.scn": scn(AC1, AC2, QUIT)}),
    R("bluesky pairs in no folder", ["bluesky", SCN, "--pairs", "{d}/no/pairs.csv"],
      "--pairs: expected an existing folder for {d}/no/pairs.csv", {"bad.scn": scn(AC1, AC2, QUIT)}),
    B("empty", "", "expected at least two aircraft (CRE commands) for a separation to measure, found 0"),
    B("comments only", "# nothing\n# here\n", "expected at least two aircraft (CRE commands) for a separation to measure, found 0"),
    B("one aircraft", scn(AC1, QUIT), "expected at least two aircraft (CRE commands) for a separation to measure, found 1"),
    B("one aircraft with --json", scn(AC1, QUIT), "expected at least two aircraft", extra=("--json",)),
    B("binary", b"\x00\x01\xff\xfe" * 20, "expected a text scenario file (BlueSky .scn), found binary data at byte 2"),
    B("NUL byte", scn(AC1, AC2 + "\0", QUIT), "expected a text scenario file (BlueSky .scn), found a NUL byte"),
    B("latitude 95", second_aircraft("52.666667", "95.0"), "line 2: CRE AC2: lat: expected a number in [-90, 90], found '95.0'"),
    B("latitude text", second_aircraft("52.666667", "north"), "line 2: CRE AC2: lat: expected a number, found 'north'"),
    B("longitude 200", second_aircraft(" 4.0 ", " 200.0 "), "line 2: CRE AC2: lon: expected a number in [-180, 180], found '200.0'"),
    B("heading text", second_aircraft(" 180 ", " south "), "line 2: CRE AC2: hdg: expected a number, found 'south'"),
    B("speed abc", second_aircraft(" 280", " abc"), "line 2: CRE AC2: spd: expected a number, found 'abc'"),
    B("speed negative", second_aircraft(" 280", " -5"), "line 2: CRE AC2: spd: expected a number in [0, 2000], found '-5'"),
    B("speed nan", second_aircraft(" 280", " nan"), "line 2: CRE AC2: spd: expected a number in [0, 2000], found 'nan'"),
    B("too few arguments", scn(AC1, "00:00:00.00>CRE AC2 A320 52.6", QUIT),
      "line 2: CRE: expected acid, type, lat, lon, hdg, alt, spd, found 3 arguments"),
    B("no QUIT and no duration", scn(AC1, AC2), "expected a QUIT in the scenario or a --duration, found neither"),
    B("bad time stamp", scn(AC1, AC2, "xx:yy>HDG AC1 90", QUIT),
      "line 3: expected a time stamp and a command, hh:mm:ss.ss>COMMAND, found 'xx:yy>HDG AC1 90', which BlueSky would skip"),
    B("no time stamp", scn(AC1, AC2, "HDG AC1 90 and more", QUIT), "line 3: expected a time stamp and a command"),
    B("a short line", scn(AC1, AC2, "0:0:0>HDG", QUIT), "line 3: expected a line of at least 10 characters, found '0:0:0>HDG'"),
    B("unknown command", scn(AC1, AC2, "00:00:01.00>FROBNICATE AC1", QUIT), "BlueSky rejected a command: Unknown command: FROBNICATE"),
    B("its own RESO against the flag", scn(AC1, AC2, "00:00:00.00>RESO MVP", QUIT),
      "line 3: RESO MVP: the scenario sets its own resolution method, which would override --reso PNCAG"),
    B("ASAS OFF against the flag", scn(AC1, AC2, "00:00:00.00>ASAS OFF", QUIT),
      "line 3: ASAS OFF: the scenario turns conflict detection off, which would override --reso PNCAG"),
]

BLUESKY_BENCH = [
    R("bluesky-bench 1e9 aircraft", ["bluesky-bench", "--sizes", "1000000000"],
      "--sizes: expected at most 10000 aircraft (BlueSky compares every pair of aircraft at each step), found 1000000000"),
    R("bluesky-bench above the limit", ["bluesky-bench", "--sizes", "500", "20000"], "--sizes: expected at most 10000 aircraft"),
    R("bluesky-bench one aircraft", ["bluesky-bench", "--sizes", "1"], "--sizes: expected a whole number of aircraft >= 2, found 1"),
    R("bluesky-bench negative", ["bluesky-bench", "--sizes", "-4"], "--sizes: expected a whole number of aircraft >= 2, found -4"),
    R("bluesky-bench text", ["bluesky-bench", "--sizes", "many"], "--sizes: invalid int value: 'many'"),
    R("bluesky-bench no sizes", ["bluesky-bench", "--sizes"], "--sizes: expected at least one argument"),
    R("bluesky-bench no minutes", ["bluesky-bench", "--minutes", "0"], "--minutes: expected a whole number of minutes >= 1, found 0"),
    R("bluesky-bench an hour", ["bluesky-bench", "--minutes", "60"], "--minutes: expected at most 59 minutes"),
    R("bluesky-bench minutes text", ["bluesky-bench", "--minutes", "2.5"], "--minutes: invalid int value: '2.5'"),
]

def _model(replace_from: str, replace_to: str, count: int = 1) -> str:
    """The bundled cor_v1.txt with a piece of text replaced ``count`` times."""
    from pncag.scenarios.encounter_model import bundled_model

    text = bundled_model().read_text()
    assert text.count(replace_from) >= count
    return text.replace(replace_from, replace_to, count)


MODEL = "{d}/model.txt"
RATES = "0 0 0 0 0 0 0 0 0 0 0.0487462 0.0505306 0.0794427 0.0827686 0 0 "
ENC = ["encounters", "--n", "5", "--out", "{d}/e.parquet"]
CAMP = ["campaign", "--n", "5", "--methods", "pncag"]

ENCOUNTERS = [
    R("encounters n zero", ["encounters", "--n", "0", "--out", "{d}/e.parquet"],
      "--n: expected a number of encounters in [1, 10,000,000], found 0"),
    R("encounters 1e12", ["encounters", "--n", "1000000000000", "--out", "{d}/e.parquet"],
      "--n: expected a number of encounters in [1, 10,000,000]"),
    R("encounters n text", ["encounters", "--n", "many", "--out", "{d}/e.parquet"], "--n: invalid int value: 'many'"),
    R("encounters no n", ["encounters", "--out", "{d}/e.parquet"], "the following arguments are required: --n"),
    R("encounters negative seed", [*ENC, "--seed", "-3"], "--seed: expected"),
    R("encounters not parquet", ["encounters", "--n", "5", "--out", "{d}/e.csv"],
      "--out: expected a file name ending in .parquet, found {d}/e.csv"),
    R("encounters out in a missing folder", ["encounters", "--n", "5", "--out", "{d}/nowhere/e.parquet"],
      "--out: expected an existing folder for {d}/nowhere/e.parquet, found no folder {d}/nowhere"),
    R("encounters out exists", ["encounters", "--n", "5", "--out", "{d}/old.parquet"],
      "--out: {d}/old.parquet exists; expected a new file, or --force to overwrite it", {"old.parquet": "earlier\n"}),
    R("encounters out empty", ["encounters", "--n", "5", "--out", ""], "--out: expected a file name, found an empty name"),
    R("encounters larger than the disk", ["encounters", "--n", "10000000", "--duration", "3600", "--out",
                                          "{d}/big.parquet"], "--out: expected room for about 3,461.0 GB on the disk of"),
    R("encounters missing model", [*ENC, "--model", "{d}/none.txt"],
      "--model: expected an encounter model file, found no such file {d}/none.txt"),
    R("encounters tca at the end", [*ENC, "--tca", "90"], "t_ca: expected a whole number of seconds in [1, duration - 1 = 89]"),
    R("encounters duration one second", [*ENC, "--duration", "1"], "duration: expected a whole number of seconds in [2, 3600]"),
    R("encounters unknown prior", [*ENC, "--prior", "flat"], "--prior: invalid choice: 'flat'"),
    R("encounters model missing a section", [*ENC, "--model", MODEL], "section",
      {"model.txt": _model("# r_initial", "# r_initiale")}),
    R("encounters model with a cyclic graph", [*ENC, "--model", MODEL], "G_initial",
      {"model.txt": _model("# G_initial\n0 0 0 0 1 1", "# G_initial\n0 1 0 0 1 1")}),
    R("encounters model with negative counts", [*ENC, "--model", MODEL], "N_initial",
      {"model.txt": _model("# N_initial\n", "# N_initial\n-5 ")}),
    R("encounters model without hmd", [*ENC, "--model", MODEL], "found none named hmd",
      {"model.txt": _model('"hmd"', '"miss"', 2)}),
    R("encounters unknown empty rule", [*ENC, "--empty-configuration", "last"],
      "--empty-configuration: invalid choice: 'last' (choose from 'first-bin', 'uniform')"),
    R("encounters unknown zero-bin rule", [*ENC, "--zero-bins", "none"],
      "--zero-bins: invalid choice: 'none' (choose from 'zero', 'uniform')"),
    R("encounters model with resample rates cut short", [*ENC, "--model", MODEL],
      "model.txt: line 69, section resample_rates: expected 16 rates (one per initial variable), found 11",
      {"model.txt": _model(RATES, "0 0 0 0 0 0 0 0 0 0 0.0487462")}),
    R("encounters model with four resample rates short", [*ENC, "--model", MODEL],
      "line 69, section resample_rates: expected 16 rates (one per initial variable), found 12",
      {"model.txt": _model(RATES, "0 0 0 0 0 0 0 0 0 0 0.0487462 0.0505306")}),
    R("encounters model with a negative resample rate", [*ENC, "--model", MODEL],
      "line 69, section resample_rates: expected probabilities per second in [0, 1], found -0.5 for \\dot h_1",
      {"model.txt": _model("0.0487462", "-0.5")}),
    R("encounters model with a NaN resample rate", [*ENC, "--model", MODEL],
      "line 69, section resample_rates: expected probabilities per second in [0, 1], found nan",
      {"model.txt": _model("0.0487462", "nan")}),
    R("encounters model with a resample rate of 7", [*ENC, "--model", MODEL],
      "line 69, section resample_rates: expected probabilities per second in [0, 1], found 7.0",
      {"model.txt": _model("0.0487462", "7")}),
    R("encounters model with an infinite bin edge", [*ENC, "--model", MODEL],
      "line 58, section boundaries: expected finite bin edges within +-1e+09 for v_1, found inf",
      {"model.txt": _model("50 100 200 300 400 500 600", "50 100 200 300 400 500 inf")}),
    R("encounters model with a bin edge of 1e308", [*ENC, "--model", MODEL],
      "line 58, section boundaries: expected finite bin edges within +-1e+09 for v_1, found 1e+308",
      {"model.txt": _model("50 100 200 300 400 500 600", "50 100 200 300 400 500 1e308")}),
    R("encounters model with a NaN bin edge", [*ENC, "--model", MODEL],
      "line 58, section boundaries: expected finite bin edges within +-1e+09 for v_1, found nan",
      {"model.txt": _model("50 100 200 300 400 500 600", "nan 100 200 300 400 500 600")}),
    R("encounters model is a folder", [*ENC, "--model", "{d}"],
      "--model: expected an encounter model file, found a folder {d}"),
    R("encounters model is a device", [*ENC, "--model", "/dev/null"],
      "--model: expected an encounter model file, found /dev/null, which is not a regular file"),
]

CAMPAIGN = [
    R("campaign n zero", ["campaign", "--n", "0"], "--n: expected a whole number of encounters in [1, 1e8], found 0"),
    R("campaign n above 1e8", ["campaign", "--n", "1000000000"], "--n: expected a whole number of encounters in [1, 1e8]"),
    R("campaign no n", ["campaign"], "--n: expected the number of encounters (or --resume DIR), found none"),
    R("campaign unknown surveillance", [*CAMP, "--surveillance", "lidar"],
      "--surveillance: expected one of perfect, adsb, radar, found 'lidar'"),
    R("campaign surveillance twice", [*CAMP, "--surveillance", "adsb,adsb"], "--surveillance: expected each of"),
    R("campaign unknown method", ["campaign", "--n", "5", "--methods", "pncag,rvo"],
      "--methods: expected one of none, pncag, pncag-optimal, pncag-direct, pncag-margin, pncag-robust, "
      "pncag-horizontal, "
      "pncag-nearer, pncag-3d, vo, orca, mvp, apf, daidalus, daidalus-pilot, daidalus-cylinder, or module:Class, found 'rvo'"),
    R("campaign no method", ["campaign", "--n", "5", "--methods", ","],
      "--methods: expected names among none, pncag, pncag-optimal, pncag-direct, pncag-margin"),
    R("campaign a method of BlueSky only", ["campaign", "--n", "5", "--methods", "pncag-3d"],
      "--methods: pncag campaign cannot fly 'pncag-3d' (it flies on sampled, loop; pncag-3d flies on bluesky, in "
      "pncag bluesky)"),
    R("campaign method twice", ["campaign", "--n", "5", "--methods", "vo,vo"], "--methods: expected each method once"),
    R("campaign a module that is not there", ["campaign", "--n", "5", "--methods", "nosuch:Policy"],
      "--methods: cannot load 'nosuch:Policy' as module:Class (No module named 'nosuch')"),
    R("campaign chunk zero", [*CAMP, "--chunk", "0"], "--chunk: expected a whole number of encounters in [1, 100000]"),
    R("campaign N at the bound", [*CAMP, "--N", "1"], "--N: expected a navigation constant N > 1"),
    R("campaign K one", [*CAMP, "--K", "1"], "--K: expected a cost weight K in [0, 1)"),
    R("campaign accel zero", [*CAMP, "--accel-limit", "0"], "--accel-limit: expected an acceleration > 0 m/s^2, found 0"),
    R("campaign accel nan", [*CAMP, "--accel-limit", "nan"], "--accel-limit: expected a finite number, found 'nan'"),
    R("campaign negative seed", [*CAMP, "--seed", "-1"], "--seed: expected"),
    R("campaign missing model", [*CAMP, "--model", "{d}/none.txt"],
      "--model: expected an encounter model file, found no such file {d}/none.txt"),
    R("campaign model missing a section", [*CAMP, "--model", MODEL], "section",
      {"model.txt": _model("# r_initial", "# r_initiale")}),
    R("campaign model with bad edges", [*CAMP, "--model", MODEL], "boundaries",
      {"model.txt": _model("0 30 60 90", "0 90 60 30")}),
    R("campaign tca at the end", [*CAMP, "--tca", "90"], "--tca: expected a whole number of seconds in [1, duration - 1 = 89]"),
    R("campaign one second", [*CAMP, "--duration", "1"], "--duration: expected a whole number of seconds in [2, 3600]"),
    R("campaign unknown prior", [*CAMP, "--prior", "flat"], "--prior: invalid choice: 'flat'"),
    R("campaign out is a file", [*CAMP, "--out", "{d}/results.md"], "--out: expected a folder, found a file {d}/results.md"),
    R("campaign out empty", [*CAMP, "--out", ""], "--out: expected a folder name, found '.'"),
    R("campaign larger than the disk", ["campaign", "--n", "100000000", "--methods",
                                        "pncag,pncag-optimal,pncag-margin,pncag-horizontal,mvp,vo,orca,apf",
                                        "--surveillance", "perfect,adsb,radar", "--out", "{d}/big"],
      "--out: expected room for about 288.0 GB on the disk of"),
    R("campaign no workers", [*CAMP, "--workers", "0"], "--workers: expected 1 to 64 worker processes, found 0"),
    R("campaign workers and a scheduler", [*CAMP, "--workers", "2", "--scheduler", "tcp://localhost:8786"],
      "--workers, --scheduler: expected one of them, found both"),
    R("campaign scheduler without an address", [*CAMP, "--scheduler", "localhost"],
      "--scheduler: expected an address tcp://HOST:PORT with a port in 1..65535, found 'localhost'"),
    R("campaign scheduler without a host", [*CAMP, "--scheduler", "tcp://"],
      "--scheduler: expected an address tcp://HOST:PORT with a port in 1..65535, found 'tcp://'"),
    R("campaign scheduler port not a number", [*CAMP, "--scheduler", "tcp://localhost:notaport"],
      "--scheduler: expected an address tcp://HOST:PORT with a port in 1..65535, found 'tcp://localhost:notaport'"),
    R("campaign scheduler port out of range", [*CAMP, "--scheduler", "tcp://localhost:99999"],
      "--scheduler: expected an address tcp://HOST:PORT with a port in 1..65535, found 'tcp://localhost:99999'"),
    R("campaign scheduler in process", [*CAMP, "--scheduler", "inproc://nothing"],
      "--scheduler: expected an address tcp://HOST:PORT with a port in 1..65535, found 'inproc://nothing'"),
    R("campaign scheduler over TLS", [*CAMP, "--scheduler", "tls://localhost:8786"],
      "--scheduler: expected an address tcp://HOST:PORT with a port in 1..65535, found 'tls://localhost:8786'"),
    R("campaign scheduler that does not answer", [*CAMP, "--scheduler", "tcp://127.0.0.1:1", "--out", "{d}/c"],
      "--scheduler: expected a Dask scheduler that answers at tcp://127.0.0.1:1 within 10 s, found none"),
    R("campaign resume without a manifest", ["campaign", "--resume", "{d}"],
      "{d}: expected a campaign folder with manifest.json, found none"),
    R("campaign resume a broken manifest", ["campaign", "--resume", "{d}"], "manifest.json: expected a campaign "
      "manifest (JSON), found", {"manifest.json": "{not json"}),
    R("campaign resume a manifest without its chunks", ["campaign", "--resume", "{d}"],
      "manifest.json: expected the key 'chunks' in the manifest, found none",
      {"manifest.json": '{"parameters": {}, "seed_scheme": "", "model_sha256": ""}'}),
    R("campaign in process with workers", [*CAMP, "--in-process", "--workers", "2"],
      "--in-process: expected no Dask option with it, found --workers"),
    R("campaign resume in process", ["campaign", "--resume", "{d}", "--in-process"],
      "--in-process: expected no Dask option with it, found --resume"),
    R("campaign resume without its model file", ["campaign", "--resume", "{d}"],
      "manifest.json: expected the campaign's model file /nonexistent/cor_v1.txt, found no such file (give --model",
      {"manifest.json": '{"parameters": {"model": "/nonexistent/cor_v1.txt", "n": 5, "seed": 0}, "seed_scheme": "", '
                        '"model_sha256": "", "chunks": {}}'}),
    R("campaign resume a manifest with an unknown parameter", ["campaign", "--resume", "{d}"],
      "manifest.json: expected a campaign's parameters, found",
      {"manifest.json": '{"parameters": {"model": "' + str(bundled_model()) + '", "n": 5, "seed": 0, "speed": 3, '
                        '"methods": ["pncag"], "surveillance": ["perfect"]}, "seed_scheme": "", "model_sha256": "", '
                        '"chunks": {}}'}),
    R("campaign resume a manifest with a wrong value", ["campaign", "--resume", "{d}"],
      "manifest.json: expected a campaign's parameters, found: n: expected a whole number of encounters",
      {"manifest.json": '{"parameters": {"model": "' + str(bundled_model()) + '", "n": -5, "seed": 0, '
                        '"methods": ["pncag"], "surveillance": ["perfect"]}, "seed_scheme": "", "model_sha256": "", '
                        '"chunks": {}}'}),
]

SCN = "{d}/bad.scn"
TRF = ["traffic", SCN]
GEN = ["traffic", "--generate", "4"]
CRE = "00:00:00.00>CRE AC1 B738 52.0 4.0 90 FL300 280\n"


def T(id, text, fragment) -> Row:
    """``pncag traffic`` on a BlueSky scenario; the fragment follows the file's name."""
    return R(f"traffic scn {id}", TRF, f"{SCN}, {fragment}", {"bad.scn": text})


TRAFFIC = [
    R("traffic neither a scenario nor --generate", ["traffic"], "SCENARIO, --generate, --geometry: expected one of a "
      "scenario file, --generate N or --geometry NAME, found none"),
    R("traffic both a scenario and --generate", [*TRF, "--generate", "3"], "found several", {"bad.scn": CRE}),
    R("traffic unknown geometry", ["traffic", "--geometry", "circle-8"], "--geometry: invalid choice: 'circle-8'"),
    R("traffic generate zero", ["traffic", "--generate", "0"], "--generate: expected"),
    R("traffic density with a scenario", [*TRF, "--density", "2"], "--density: expected it with --generate only",
      {"bad.scn": CRE}),
    R("traffic density too high", [*GEN, "--density", "1000"], "--density: expected at most"),
    R("traffic density zero", [*GEN, "--density", "0"], "--density: expected aircraft per 10,000 km^2 > 0"),
    R("traffic duration zero", [*GEN, "--duration", "0"], "--duration: expected a number > 0, found 0"),
    R("traffic duration nan", [*GEN, "--duration", "nan"], "--duration: expected a finite number, found 'nan'"),
    R("traffic dt negative", [*GEN, "--dt=-1"], "--dt: expected a time step > 0 s, found -1"),
    R("traffic sensor range zero", [*GEN, "--sensor-range", "0"], "--sensor-range: expected a number > 0, found 0"),
    R("traffic sensor range below the zone", [*GEN, "--sensor-range", "1"],
      "--sensor-range: expected at least the safety radius (9260 m), found 1000 m"),
    R("traffic unknown reso", [*GEN, "--reso", "SSD"],
      "--reso: expected one of OFF, PNCAG, PNCAGROBUST, MVP (BlueSky's names of the methods none, pncag, pncag-robust, mvp), found 'SSD'"),
    R("traffic a method the engine has not", [*GEN, "--method", "vo"],
      "--method: pncag traffic cannot fly 'vo' (it flies on traffic; vo flies on loop, sampled, in pncag campaign, compare); "
      "pncag traffic flies: none, pncag, pncag-robust, mvp"),
    R("traffic animation of another kind", [*GEN, "--animate", "{d}/a.avi"],
      "--animate: expected a file ending in .gif or .mp4, found 'a.avi'"),
    R("traffic not a .scn", ["traffic", "{d}/s.toml"], "SCENARIO: expected a BlueSky scenario file ending in .scn, "
      "found 's.toml'", {"s.toml": "name = 'x'\n"}),
    R("traffic missing scn", ["traffic", "{d}/none.scn"], "{d}/none.scn: expected a BlueSky scenario file, found no "
      "such file"),
    R("traffic out is a file", [*GEN, "--out", "{d}/results.md"], "--out: expected a folder, found a file"),
    R("traffic out empty", [*GEN, "--out", ""], "--out: expected a folder name, found '.'"),
    R("traffic dt 1e-9", [*GEN, "--dt", "1e-9"], "--dt: expected a step in [0.01, 5] s"),
    R("traffic dt 600", [*GEN, "--dt", "600"], "--dt: expected a step in [0.01, 5] s"),
    R("traffic too many steps", [*GEN, "--duration", "1e308"],
      "--duration: expected at most 2,000,000 steps of dt = 1 s (2,000,000 s), found 1e+308 s"),
    R("traffic generate 1e9", ["traffic", "--generate", "1000000000"],
      "--generate: expected 2 to 100,000 aircraft, found 1,000,000,000"),
    R("traffic generate of 30 digits", ["traffic", "--generate", "123456789012345678901234567890"],
      "--generate: expected 2 to 100,000 aircraft, found 123,456,789,012,345,678,901,234,567,890"),
    R("traffic density 1e-300", [*GEN, "--density", "1e-300"],
      "--density: expected at least 0.01 aircraft per 10,000 km^2"),
    R("traffic animation in a missing folder", [*GEN, "--animate", "{d}/none/a.gif"],
      "--animate: expected an existing folder for {d}/none/a.gif, found no folder {d}/none"),
    T("unknown command", CRE + "00:00:01.00>LNAV AC1 ON\n", "line 2: expected one of the commands CRE, DEST, ADDWPT, "
      "ASAS, RESO, ZONER, ZONEDH, DT, HOLD, OP (the traffic engine takes only these), found '00:00:01.00>LNAV AC1 ON'"),
    T("no time stamp", "CRE AC1 B738 52 4 90 FL300 280\n", "line 1: expected a timed command"),
    T("bad time stamp", "0:0>CRE AC1 B738 52 4 90 FL300 280\n", "line 1: expected a time HH:MM:SS.ss before '>'"),
    T("CRE too short", "00:00:00.00>CRE AC1 B738 52.0 4.0\n", "line 1: expected CRE with valid arguments"),
    T("CRE latitude out of range", "00:00:00.00>CRE AC1 B738 95.0 4.0 90 FL300 280\n",
      "line 1: expected CRE with valid arguments (a latitude in [-90, 90] deg, found 95.0)"),
    T("CRE zero speed", "00:00:00.00>CRE AC1 B738 52.0 4.0 90 FL300 0\n", "line 1: expected CRE with valid arguments "
      "(a calibrated airspeed in (0, 1,000] kt, found 0)"),
    T("CRE text speed", "00:00:00.00>CRE AC1 B738 52.0 4.0 90 FL300 fast\n", "line 1: expected CRE with valid arguments"),
    T("CRE twice", CRE + CRE, "line 2: expected a new callsign (aircraft AC1 is created twice)"),
    T("DEST before CRE", "00:00:00.00>DEST AC1 52.5 4.5\n" + CRE, "line 1: expected an aircraft created before"),
    T("RESO unknown", CRE + "00:00:00.00>RESO SSD\n", "line 2: expected RESO with valid arguments (RESO PNCAG, "
      "RESO MVP or RESO OFF)"),
    T("ZONER zero", CRE + "00:00:00.00>ZONER 0\n", "line 2: expected ZONER with valid arguments (a radius in (0, 100] NM, "
      "found 0)"),
    T("DT negative", CRE + "00:00:00.00>DT -1\n", "line 2: expected DT with valid arguments (a step in [0.01, 5] s, found -1)"),
    T("CRE speed 1e308", "00:00:00.00>CRE AC1 B738 52 4 90 FL300 1e308\n",
      "line 1: expected CRE with valid arguments (a calibrated airspeed in (0, 1,000] kt, found 1e308)"),
    T("CRE speed 100000 kt", "00:00:00.00>CRE AC1 B738 52 4 90 FL300 100000\n",
      "line 1: expected CRE with valid arguments (a calibrated airspeed in (0, 1,000] kt, found 100000)"),
    T("CRE speed nan", "00:00:00.00>CRE AC1 B738 52 4 90 FL300 nan\n",
      "line 1: expected CRE with valid arguments (a calibrated airspeed in (0, 1,000] kt, found nan)"),
    T("CRE heading inf", "00:00:00.00>CRE AC1 B738 52 4 inf FL300 280\n",
      "line 1: expected CRE with valid arguments (a heading in [-360, 360] deg, found inf)"),
    T("CRE longitude nan", "00:00:00.00>CRE AC1 B738 52 nan 90 FL300 280\n",
      "line 1: expected CRE with valid arguments (a longitude in [-180, 180] deg, found nan)"),
    T("CRE altitude 1e10 ft", "00:00:00.00>CRE AC1 B738 52 4 90 1e10 280\n",
      "line 1: expected CRE with valid arguments (an altitude in [-2,000, 100,000] ft (FL1000), found 1E10)"),
    T("CRE altitude FL1e308", "00:00:00.00>CRE AC1 B738 52 4 90 FL1e308 280\n",
      "line 1: expected CRE with valid arguments (an altitude in [-2,000, 100,000] ft (FL1000), found inf)"),
    T("DEST latitude 95", CRE + "00:00:00.00>DEST AC1 95 4\n",
      "line 2: expected DEST with valid arguments (a latitude in [-90, 90] deg, found 95)"),
    T("ADDWPT altitude inf", CRE + "00:00:00.00>ADDWPT AC1 52.2 4.2 inf\n",
      "line 2: expected ADDWPT with valid arguments (an altitude in [-2,000, 100,000] ft (FL1000), found INF)"),
    T("a time of nan seconds", "00:00:nan>CRE AC1 B738 52 4 90 FL300 280\n", "line 1: expected a time HH:MM:SS.ss before '>'"),
    T("ZONER nan", CRE + "00:00:00.00>ZONER nan\n", "line 2: expected ZONER with valid arguments (a radius in (0, 100] NM, "
      "found nan)"),
    T("ZONEDH inf", CRE + "00:00:00.00>ZONEDH inf\n",
      "line 2: expected ZONEDH with valid arguments (a half-height in (0, 10,000] ft, found inf)"),
    T("DT nan", CRE + "00:00:00.00>DT nan\n", "line 2: expected DT with valid arguments (a step in [0.01, 5] s, found nan)"),
    T("DT 1e-7", CRE + "00:00:00.00>DT 0.0000001\n",
      "line 2: expected DT with valid arguments (a step in [0.01, 5] s, found 0.0000001)"),
    T("DT 500", CRE + "00:00:00.00>DT 500\n", "line 2: expected DT with valid arguments (a step in [0.01, 5] s, found 500)"),
    T("ASAS maybe", CRE + "00:00:00.00>ASAS MAYBE\n", "line 2: expected ASAS with valid arguments"),
    R("traffic scn without aircraft", TRF, "{d}/bad.scn: expected at least one CRE command, found none",
      {"bad.scn": "00:00:00.00>ASAS ON\n"}),
]

TB = ["traffic-bench", "--sizes", "100", "--bluesky-sizes"]
TRAFFIC_BENCH = [
    R("traffic-bench one aircraft", ["traffic-bench", "--sizes", "1"], "--sizes: expected"),
    R("traffic-bench too many aircraft", ["traffic-bench", "--sizes", "100000"], "--sizes: expected"),
    R("traffic-bench too many BlueSky aircraft", ["traffic-bench", "--sizes", "100", "--bluesky-sizes", "20000"],
      "--bluesky-sizes: expected"),
    R("traffic-bench no sizes", ["traffic-bench", "--sizes"], "--sizes: expected at least one argument"),
    R("traffic-bench duration zero", [*TB, "--duration", "0"], "--duration: expected a time > 0 s, found 0"),
    R("traffic-bench no BlueSky steps", [*TB, "--bluesky-steps", "0"], "--bluesky-steps: expected"),
    R("traffic-bench negative seed", [*TB, "--seed", "-1"], "--seed: expected"),
    R("traffic-bench text size", ["traffic-bench", "--sizes", "many"], "--sizes: invalid int value: 'many'"),
    R("traffic-bench out is a file", [*TB, "--out", "{d}/results.md"], "--out: expected a folder, found a file"),
]

MF = "{d}/methods.toml"
METHOD_FILES = [
    R("methods unknown command", ["methods", "--command", "simulate"], "argument --command: invalid choice: 'simulate'"),
    R("methods file missing", ["methods", "--method-file", "{d}/none.toml"],
      "{d}/none.toml: expected a TOML method file, found no such file"),
    R("methods file not TOML", ["methods", "--method-file", MF], "{d}/methods.toml: expected TOML, found a syntax error",
      {"methods.toml": "[methods.a\nclass = 1\n"}),
    R("methods file without methods", ["methods", "--method-file", MF],
      "{d}/methods.toml: expected tables [methods.NAME] and nothing else, found ['method']",
      {"methods.toml": '[method.a]\nbase = "pncag"\n'}),
    R("methods file class and base", ["methods", "--method-file", MF],
      "{d}/methods.toml: [methods.a]: expected exactly one of class = \"module:Class\", base = \"<built-in>\" or "
      "observation = \"module:callable\", found ['base', 'class']",
      {"methods.toml": '[methods.a]\nbase = "pncag"\nclass = "x:Y"\n'}),
    R("methods file observation policy not loadable", ["methods", "--method-file", MF],
      "{d}/methods.toml: [methods.a]: cannot load 'nosuch_module_x:act' as module:callable",
      {"methods.toml": '[methods.a]\nobservation = "nosuch_module_x:act"\n'}),
    R("methods file observation policy not callable", ["methods", "--method-file", MF],
      "{d}/methods.toml: [methods.a]: expected a callable on observations, found float",
      {"methods.toml": '[methods.a]\nobservation = "math:pi"\n'}),
    R("methods file observation policy bad slots", ["methods", "--method-file", MF],
      "{d}/methods.toml: [methods.a]: slots: expected a whole number of intruder slots >= 1, found 0",
      {"methods.toml": '[methods.a]\nobservation = "math:sqrt"\nslots = 0\n'}),
    R("methods file observation policy bad order", ["methods", "--method-file", MF],
      "{d}/methods.toml: [methods.a]: order: expected one of identity, range, found 'random'",
      {"methods.toml": '[methods.a]\nobservation = "math:sqrt"\norder = "random"\n'}),
    R("methods file observation factory fails", ["methods", "--method-file", MF],
      "{d}/methods.toml: [methods.a]: math:sqrt(x=) fails:",
      {"methods.toml": '[methods.a]\nobservation = "math:sqrt"\nparams = {x = "a"}\n'}),
    R("methods file observation with options", ["methods", "--method-file", MF],
      "{d}/methods.toml: [methods.a]: expected keys among dimensions, observation, order, params, slots, summary, "
      "found ['options']", {"methods.toml": '[methods.a]\nobservation = "math:sqrt"\noptions = {x = 1}\n'}),
    R("methods file unknown base", ["methods", "--method-file", MF],
      "{d}/methods.toml: [methods.a]: base: expected a built-in method (none, pncag,",
      {"methods.toml": '[methods.a]\nbase = "pncag-fast"\n'}),
    R("methods file unknown option", ["methods", "--method-file", MF],
      "{d}/methods.toml: [methods.a]: options: expected a table of nav_constant, weight, margin, detection_range, "
      "look_ahead, avoidance_plane, time_constant, one_sided, side_release, resolution_margin, graze_tolerance, "
      "reachable_side, union_fallback, yield_rate, reachable_sense, found ['N']",
      {"methods.toml": '[methods.a]\nbase = "pncag"\noptions = {N = 4}\n'}),
    R("methods file side release negative", ["methods", "--method-file", MF],
      "{d}/methods.toml: [methods.a]: options: side_release: expected a fraction rho >= 0 of the law's radius (inf "
      "for the paper's law), found -0.5",
      {"methods.toml": '[methods.a]\nbase = "pncag-robust"\noptions = {side_release = -0.5}\n'}),
    R("methods file resolution margin below 1", ["methods", "--method-file", MF],
      "{d}/methods.toml: [methods.a]: options: resolution_margin: expected a factor in [1, 2], found 0.95",
      {"methods.toml": '[methods.a]\nbase = "pncag-robust"\noptions = {resolution_margin = 0.95}\n'}),
    R("methods file graze tolerance above one half", ["methods", "--method-file", MF],
      "{d}/methods.toml: [methods.a]: options: graze_tolerance: expected a fraction in [0, 0.5] of the law's radius, "
      "found 0.7", {"methods.toml": '[methods.a]\nbase = "pncag-robust"\noptions = {graze_tolerance = 0.7}\n'}),
    R("methods file reachable_side not a boolean", ["methods", "--method-file", MF],
      "{d}/methods.toml: [methods.a]: options.reachable_side: expected true or false, found 'yes'",
      {"methods.toml": '[methods.a]\nbase = "pncag-robust"\noptions = {reachable_side = "yes"}\n'}),
    R("methods file union_fallback not a boolean", ["methods", "--method-file", MF],
      "{d}/methods.toml: [methods.a]: options.union_fallback: expected true or false, found 'on'",
      {"methods.toml": '[methods.a]\nbase = "pncag-robust"\noptions = {union_fallback = "on"}\n'}),
    R("methods file one_sided not a boolean", ["methods", "--method-file", MF],
      "{d}/methods.toml: [methods.a]: options.one_sided: expected true or false, found 1",
      {"methods.toml": '[methods.a]\nbase = "pncag-robust"\noptions = {one_sided = 1}\n'}),
    R("methods file time constant not positive", ["methods", "--method-file", MF],
      "{d}/methods.toml: [methods.a]: options: time_constant: expected a time tau > 0 s (inf for the paper's law), "
      "found -1", {"methods.toml": '[methods.a]\nbase = "pncag-robust"\noptions = {time_constant = -1.0}\n'}),
    R("methods file N below the bound", ["methods", "--method-file", MF],
      "{d}/methods.toml: [methods.a]: options: nav_constant: expected a navigation constant N > 1",
      {"methods.toml": '[methods.a]\nbase = "pncag"\noptions = {nav_constant = 0.5}\n'}),
    R("methods file option a string", ["methods", "--method-file", MF],
      "{d}/methods.toml: [methods.a]: options.margin: expected a number, found 'wide'",
      {"methods.toml": '[methods.a]\nbase = "pncag"\noptions = {margin = "wide"}\n'}),
    R("methods file a built-in again", ["methods", "--method-file", MF],
      "{d}/methods.toml: [methods.pncag]: expected a new name, found the built-in method 'pncag'",
      {"methods.toml": '[methods.pncag]\nbase = "pncag"\n'}),
    R("methods file class not a policy", ["methods", "--method-file", MF],
      "{d}/methods.toml: [methods.a]: expected 'math:sqrt' to name a subclass of pncag.policies.Policy",
      {"methods.toml": '[methods.a]\nclass = "math:sqrt"\n'}),
    R("methods file parameter the class has not", ["methods", "--method-file", MF],
      "{d}/methods.toml: [methods.a]: VelocityObstacle(nosuch=) fails:",
      {"methods.toml": '[methods.a]\nclass = "pncag.policies.velocity_obstacle:VelocityObstacle"\n'
                       'params = {nosuch = 1}\n'}),
    R("compare with a method file of an unknown key", ["compare", "--method-file", MF, "--methods", "a"],
      "{d}/methods.toml: [methods.a]: expected keys among base, options, summary, found ['params']",
      {"methods.toml": '[methods.a]\nbase = "pncag"\nparams = {x = 1}\n'}),
    R("campaign a planar method", [*CAMP[:-1], "tests.policies.turn_right:TurnRight"],
      "--methods: expected methods with a 3-D form (the encounter model is 3-D), found "
      "'tests.policies.turn_right:TurnRight', which flies in 2-D only"),
    R("campaign method file missing", [*CAMP, "--method-file", "{d}/none.toml"],
      "{d}/none.toml: expected a TOML method file, found no such file"),
    R("batch a 3-D method", ["batch", "--n", "5", "--seed", "1", "--method", "pncag-horizontal"],
      "--method: expected a method with a 2-D form (pncag batch flies generated planar encounters), found "
      "pncag-horizontal"),
    R("batch a loop method", ["batch", "--n", "5", "--seed", "1", "--method", "vo"],
      "--method: pncag batch cannot fly 'vo' (it flies on batch; vo flies on loop, sampled, in pncag campaign, compare); "
      "pncag batch flies: none, pncag, pncag-optimal, pncag-horizontal"),
]

TOP = [
    R("pncag without a command", [], "the following arguments are required: COMMAND"),
    R("pncag unknown command", ["simulat"], "invalid choice: 'simulat'"),
    R("pncag unknown option", ["--verbose"], "the following arguments are required: COMMAND"),
]

#: Every row, by command.
BY_COMMAND = {
    "reproduce": REPRODUCE, "simulate": SIMULATE, "optimal-n": OPTIMAL_N, "batch": BATCH, "bench": BENCH,
    "compare": COMPARE, "encounters": ENCOUNTERS, "campaign": CAMPAIGN, "traffic": TRAFFIC,
    "traffic-bench": TRAFFIC_BENCH, "bluesky": BLUESKY, "bluesky-bench": BLUESKY_BENCH, "methods": METHOD_FILES,
    "(none)": TOP,
}
#: The rows that take seconds: BlueSky started, a run written out, a scheduler's timeout
SLOW_ROWS = {"bluesky unknown command", "campaign scheduler that does not answer", "reproduce out cannot be written",
             "reproduce out is a file", "compare a user's method that commands NaN"}
ROWS = [row._replace(slow=row.id in SLOW_ROWS) for rows in BY_COMMAND.values() for row in rows]
assert SLOW_ROWS <= {row.id for row in ROWS}
