"""DAIDALUS encounter files (.daa), written here from the format's description, read and flown."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from pncag.cli import main
from pncag.output import JSON_KEYS
from pncag.scenarios.daidalus import DaaFileError, daa_encounters, read_daa

KNOT = 1852.0 / 3600.0
DEG = 1.0 / (111320.0 * math.cos(math.radians(37.0)))  # degrees of longitude per metre at 37 N, nearly


def head_on_daa(sep=",", velocity="polar", extra=False, comment=True) -> str:
    """A head-on at 10,000 ft, 6 NM apart, 250 kt each; the intruder descends at 500 fpm."""
    v = 250 * KNOT
    head = ["NAME", "lat", "lon", "alt"] + (["trk", "gs", "vs"] if velocity == "polar" else ["vx", "vy", "vz"]) + ["time"]
    units = ["[none]", "[deg]", "[deg]", "[ft]"] + (["[deg]", "[knot]", "[fpm]"] if velocity == "polar"
                                                   else ["[m/s]", "[m/s]", "[m/s]"]) + ["[s]"]
    if extra:
        head += ["heading", "alerter", "s_EW_std"]
        units += ["[deg]", "unitless", "[nmi]"]
    lines = (["# a head-on; the intruder descends through the ownship's level"] if comment else [])
    lines += [(sep + " ").join(head) if sep == "," else sep.join(head), (sep + " ").join(units) if sep == "," else sep.join(units)]
    for k in range(5):
        t = 30 * k
        for name, lon, alt, trk, vs in (("own", -76.0 + v * t * DEG, 10000.0, 90.0, 0.0),
                                        ("intr", -76.0 + (11112.0 - v * t) * DEG, 10180.0 - 500.0 * t / 60.0, 270.0,
                                         -500.0)):
            if velocity == "polar":
                vel = [f"{trk:g}", "250", f"{vs:g}"]
            else:
                east = v if trk == 90.0 else -v
                vel = [f"{east:.6f}", "0", f"{vs * 0.3048 / 60:.6f}"]
            cells = [name, "37.0", f"{lon:.7f}", f"{alt:g}", *vel, f"{t}"]
            if extra:
                cells += [f"{trk:g}", "1", "0.01"]
            lines.append((sep + " ").join(cells) if sep == "," else sep.join(cells))
    return "\n".join(lines) + "\n"


def write(tmp_path, text, name="enc.daa"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_a_daa_file_is_read_in_si_units_in_a_local_frame(tmp_path):
    own, (intr,) = read_daa(write(tmp_path, head_on_daa()))
    assert own.name == "own" and intr.name == "intr"
    np.testing.assert_allclose(own.position[0], [0.0, 0.0, 3048.0], atol=1e-6)
    np.testing.assert_allclose(intr.position[0, 0], 11112.0, rtol=2e-3)  # east, 6 NM
    np.testing.assert_allclose(intr.position[0, 2], 10180 * 0.3048, atol=1.0)
    np.testing.assert_allclose(own.velocity[0], [250 * KNOT, 0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(intr.velocity[0], [-250 * KNOT, 0.0, -500 * 0.3048 / 60], atol=1e-9)
    np.testing.assert_array_equal(own.t, [0, 30, 60, 90, 120])


@pytest.mark.parametrize("variant", [dict(sep=" "), dict(sep="\t"), dict(velocity="vector"), dict(extra=True),
                                     dict(comment=False)], ids=["spaces", "tabs", "vx vy vz", "extra columns",
                                                                "no comment"])
def test_the_variants_of_the_format_read_alike(tmp_path, variant):
    base_own, (base,) = read_daa(write(tmp_path, head_on_daa(), "a.daa"))
    own, (intr,) = read_daa(write(tmp_path, head_on_daa(**variant), "b.daa"))
    np.testing.assert_allclose(intr.position, base.position, atol=1e-6)
    np.testing.assert_allclose(intr.velocity, base.velocity, atol=1e-6)
    np.testing.assert_allclose(own.position, base_own.position, atol=1e-6)


def test_the_encounter_starts_from_the_ownships_first_state_with_its_goal_on_its_course(tmp_path):
    enc = daa_encounters(write(tmp_path, head_on_daa()))
    covered = np.sum(np.linalg.norm(np.diff(enc.ownship.position, axis=0), axis=1))
    np.testing.assert_allclose(enc.goal[0], enc.ownship_position[0] + [covered, 0.0, 0.0], atol=1e-6)
    p, v = enc.intruder_model.state(45.0)
    # between the states at 30 s and 60 s (the parallel of latitude bends off the tangent plane by metres)
    np.testing.assert_allclose(p[0], enc.intruders[0].position[1] + (enc.intruders[0].position[2] -
                                                                       enc.intruders[0].position[1]) / 2, atol=1.0)


@pytest.mark.slow
def test_pncag_simulate_flies_a_daa_file_around_the_do365_cylinder(tmp_path, capsys):
    path = write(tmp_path, head_on_daa())
    assert main(["simulate", str(path), "--out", str(tmp_path / "out"), "--json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert list(obj) == list(JSON_KEYS) and obj["case"] == "enc_intr"
    assert obj["los"] is False and obj["nmac"] is False and obj["arrival_time_s"] is not None
    # unmitigated they would pass within a few metres horizontally and well inside 450 ft vertically
    assert obj["min_horizontal_separation_m"] < 1219.2 and obj["vertical_separation_at_min_m"] > 137.16
    assert (tmp_path / "out" / "case_enc_intr.png").stat().st_size > 0
    assert main(["simulate", str(path), "--out", str(tmp_path / "out2"), "--json", "--look-ahead", "20"]) == 0
    late = json.loads(capsys.readouterr().out)
    assert late["avoidance_time_s"] < obj["avoidance_time_s"]


def test_the_daa_options_are_refused_with_a_scenario_file(tmp_path, capsys):
    from pathlib import Path

    example = Path(__file__).resolve().parents[2] / "examples" / "case_I.toml"
    assert main(["simulate", str(example), "--look-ahead", "60", "--out", str(tmp_path)]) == 2
    assert "--look-ahead: expected it with a .daa file only" in capsys.readouterr().err


@pytest.mark.parametrize("edit, fragment", [
    (lambda t: t.replace("[knot]", "[furlong]"), "line 3, column 'gs': expected a unit among [knot]"),
    (lambda t: t.replace("NAME, lat", "ID, lat"), "line 2: expected a header with a NAME column"),
    (lambda t: t.replace(", vs,", ", climb,"), "line 2: expected the columns trk, gs, vs (or vx, vy, vz)"),
    (lambda t: t.replace("[s]", "[s], [m]"), "line 3: expected 8 units, one per column of line 2, found 9"),
    (lambda t: t.replace("own, 37.0,", "own, north,", 1), "line 4, column 'lat': expected a number, found 'north'"),
    (lambda t: t.replace("own, 37.0,", "own, 97.0,", 1), "line 4, column 'lat': expected degrees in [-90, 90]"),
    (lambda t: t.replace("own, 37.0,", "own, nan,", 1), "line 4, column 'lat': expected a finite number"),
    (lambda t: t.replace(", 250, 0, 30", ", 250, 0, 0"), "line 6, column 'time': expected times increasing"),
    (lambda t: "\n".join(ln for ln in t.splitlines() if not ln.startswith("intr")) + "\n",
     "expected an ownship and at least one intruder (two names), found 1: own"),
    (lambda t: t.replace(", 250, 0, 0", ", 25000, 0, 0"), "line 4: expected a speed of at most 1000 m/s"),
    (lambda t: "\n".join(ln for ln in t.splitlines() if not (ln.startswith("own") and not ln.endswith(" 0"))) + "\n",
     "expected at least 2 states of the ownship own"),
    (lambda t: t.splitlines()[0] + "\n", "expected a header line, a units line and states, found 0 lines"),
])
def test_a_malformed_daa_file_is_named_with_its_line_and_column(tmp_path, capsys, edit, fragment):
    path = write(tmp_path, edit(head_on_daa()))
    with pytest.raises(DaaFileError) as info:
        daa_encounters(path)
    assert f"{path}: " in str(info.value) and fragment in str(info.value), str(info.value)
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "results.md").write_text("earlier\n")
    assert main(["simulate", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert fragment in err and "Traceback" not in err
    assert (tmp_path / "out" / "results.md").read_text() == "earlier\n"


@pytest.mark.slow
def test_pncag_compare_flies_a_daa_file_as_a_3d_set(tmp_path, capsys):
    path = write(tmp_path, head_on_daa())
    out = tmp_path / "cmp"
    assert main(["compare", "--n", "2", "--per-track", "1", "--methods", "none,pncag,orca", "--daa", str(path),
                 "--out", str(out), "--json"]) == 0
    rows = {r["method"]: r for r in json.loads(capsys.readouterr().out)}
    assert rows["none"]["daa_los_rate"] == 1.0 and rows["pncag"]["daa_los_rate"] == 0.0
    # ORCA flies it in 3-D too, through RVO2-3D
    assert rows["orca"]["daa_los_rate"] is not None
    text = (out / "report.md").read_text()
    assert f"## NASA DAIDALUS encounters ({path})" in text and "(intr)" in text
    # a malformed file: named, and the earlier report kept
    bad = write(tmp_path, head_on_daa().replace("[knot]", "[furlong]"), "bad.daa")
    assert main(["compare", "--n", "4", "--per-track", "1", "--methods", "pncag", "--daa", str(bad),
                 "--out", str(out)]) == 2
    assert f"{bad}: line 3, column 'gs': expected a unit among" in capsys.readouterr().err
    assert (out / "report.md").read_text() == text
    assert main(["compare", "--daa", str(tmp_path / "none.daa")]) == 2
    assert "--daa: expected a DAIDALUS encounter file (.daa), found no such file" in capsys.readouterr().err


def crossing_daa(single=False) -> str:
    """The ownship east at 100 m/s; an intruder that first appears at t = 60 s 3 km east and 3 km north of the
    ownship's start, flying north at 100 m/s, away from it. Extrapolated back to t = 0 it would cross the
    ownship's position at t = 30 s."""
    lines = ["NAME, sx, sy, sz, vx, vy, vz, time", "[none], [m], [m], [m], [m/s], [m/s], [m/s], [s]"]
    for t in range(0, 181, 30):
        lines.append(f"own, {100.0 * t}, 0, 1000, 100, 0, 0, {t}")
        if t >= 60 and (not single or t == 60):
            lines.append(f"late, 3000, {3000.0 + 100.0 * (t - 60)}, 1000, 0, 100, 0, {t}")
    return "\n".join(lines) + "\n"


@pytest.mark.slow  # four closed-loop runs with their figures: in `make test`, not in the fast tier
@pytest.mark.parametrize("single", [False, True])
def test_an_aircraft_that_appears_later_exists_only_from_its_first_state(tmp_path, capsys, single):
    path = write(tmp_path, crossing_daa(single))
    model = daa_encounters(path).intruder_model
    p, v = model.state(59.9)
    assert np.all(np.isnan(p)) and np.all(np.isnan(v))
    p, v = model.state(90.0)
    np.testing.assert_allclose(p[0], [3000.0, 6000.0, 1000.0], atol=1e-6)
    np.testing.assert_allclose(v[0], [0.0, 100.0, 0.0], atol=1e-6)
    for method in ("none", "pncag", "vo", "mvp"):
        assert main(["simulate", str(path), "--method", method, "--out", str(tmp_path / method), "--json"]) == 0
        row = json.loads(capsys.readouterr().out)
        # the least separation is where it appears (3 km east and north of the ownship), not a collision at
        # 30 s; nothing to avoid: it appears diverging, far outside the cylinder
        assert row["min_separation_m"] == pytest.approx(math.hypot(3000.0, 3000.0), abs=1.0), method
        assert row["t_min_separation_s"] == pytest.approx(60.0, abs=0.1), method
        assert row["avoidance_time_s"] == 0.0 and not row["los"], method


@pytest.mark.slow  # seconds of the NumPy loop: in make test, not in make test-fast
def test_simulate_flies_a_daa_file_with_a_method_of_the_registry(tmp_path, capsys):
    path = write(tmp_path, head_on_daa())
    assert main(["simulate", str(path), "--method", "vo", "--out", str(tmp_path / "vo"), "--json"]) == 0
    vo = json.loads(capsys.readouterr().out)
    assert vo["los"] is False and vo["avoidance_time_s"] > 0
    assert main(["simulate", str(path), "--method", "none", "--out", str(tmp_path / "none"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["los"] is True
    assert main(["simulate", str(path), "--method", "warp", "--out", str(tmp_path / "x")]) == 2
    assert "warp" in capsys.readouterr().err
    from pathlib import Path

    example = Path(__file__).resolve().parents[2] / "examples" / "case_I.toml"
    assert main(["simulate", str(example), "--method", "vo", "--out", str(tmp_path)]) == 2
    assert "--method: expected it with a .daa file only" in capsys.readouterr().err
