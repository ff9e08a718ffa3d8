"""The one table of methods (:mod:`pncag.policies.registry`): every entry, every command's view of it, and
users' methods with their parameters."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from pncag.cli import main
from pncag.core.errors import InputError
from pncag.core.gains import DirectOptimalGain, FixedGain, PaperOptimalGain
from pncag.model import GuidanceConfig
from pncag.policies import PNCAGPolicy, make_policy
from pncag.policies.registry import (COMMAND_ENGINES, DEFAULTS, ENGINES, REGISTRY, forget_added, method_table,
                                     methods_for, read_method_file, resolve, resolve_list)

#: the variants the package flies, each with the policy it must build, written out by hand
VARIANTS = {
    "pncag": (FixedGain, "any", None, "clear"),
    "pncag-optimal": (PaperOptimalGain, "any", None, "clear"),
    "pncag-direct": (DirectOptimalGain, "any", None, "clear"),
    "pncag-margin": (FixedGain, "any", None, "clear"),
    "pncag-horizontal": (FixedGain, "horizontal", None, "clear"),
    "pncag-nearer": (FixedGain, "any", None, "nearer"),
    "pncag-3d": (FixedGain, "any", None, "clear"),
    "pncag-robust": (FixedGain, "any", None, "clear"),
}


@pytest.fixture(autouse=True)
def _clean_table():
    yield
    forget_added()


def test_every_variant_in_use_is_an_entry_with_its_policy():
    assert set(VARIANTS) | {"none", "vo", "orca", "mvp", "apf", "daidalus", "daidalus-pilot", "daidalus-cylinder"} == set(REGISTRY)
    options = GuidanceConfig(gain=FixedGain(4.0), weight=0.6)
    for name, (gain, plane, margin, side) in VARIANTS.items():
        policy = REGISTRY[name].policy(options)
        assert isinstance(policy, PNCAGPolicy) and policy.name == name
        assert type(policy.gain) is gain and policy.plane == plane and policy.side_rule == side
        if gain is FixedGain:
            assert policy.gain.nav_constant == 4.0
        else:
            assert policy.gain.weight == 0.6
    for name in ("none", "vo", "orca", "mvp", "apf"):
        assert make_policy(name).name == name
    # the robust PNCAG: (R1) at 3 s, (R2), (R3) at 0.1 R, (R4) at 1.05, (R5) at 0.01 R with the reachable
    # side, (R6), (R7) at 0.003 rad/s, (R8), a 120 s look-ahead and the robust margin; the paper's law elsewhere
    robust = REGISTRY["pncag-robust"].policy(options)
    assert (robust.time_constant, robust.one_sided, robust.side_release, robust.resolution_margin,
            robust.graze_tolerance, robust.reachable_side, robust.union_fallback, robust.yield_rate,
            robust.reachable_sense, robust.look_ahead) == (3.0, True, 0.1, 1.05, 0.01, True, True, 0.003, True, 120.0)
    assert REGISTRY["pncag-robust"].robust and not REGISTRY["pncag"].robust
    # a command's own resolution margin, where it gives one, is flown in place of the default
    assert REGISTRY["pncag-robust"].policy(GuidanceConfig(resolution_margin=1.2)).resolution_margin == 1.2
    for name in set(VARIANTS) - {"pncag-robust"}:
        p = REGISTRY[name].policy(options)
        assert (p.time_constant, p.one_sided, p.side_release, p.resolution_margin, p.graze_tolerance,
                p.reachable_side, p.union_fallback, p.yield_rate, p.reachable_sense) == (
            math.inf, False, math.inf, 1.0, 0.0, False, False, math.inf, False), name


def test_each_command_flies_exactly_the_entries_of_its_engines():
    for command, engines in COMMAND_ENGINES.items():
        expected = sorted(m.name for m in REGISTRY.values() if set(m.engines) & set(engines))
        assert sorted(methods_for(command)) == expected
        assert set(DEFAULTS[command]) <= set(methods_for(command))
    # by hand: what each engine flies
    assert sorted(methods_for("traffic")) == ["daidalus", "daidalus-cylinder", "daidalus-pilot", "mvp", "none",
                                              "pncag", "pncag-robust"]
    assert sorted(methods_for("batch")) == ["none", "pncag", "pncag-horizontal", "pncag-optimal"]
    assert sorted(methods_for("bluesky")) == ["mvp", "none", "pncag", "pncag-3d", "pncag-robust"]
    assert REGISTRY["pncag-robust"].engine_for("campaign") == "sampled"  # compiled where pncag is
    assert "pncag-margin" in methods_for("campaign") and "pncag-margin" not in methods_for("compare")


def test_a_command_that_cannot_fly_a_method_names_those_it_can():
    with pytest.raises(InputError) as err:
        resolve("vo", "traffic")
    text = str(err.value)
    assert "pncag traffic cannot fly 'vo'" in text and "vo flies on loop" in text
    assert text.endswith("pncag traffic flies: none, pncag, pncag-robust, mvp, daidalus, daidalus-pilot, "
                         "daidalus-cylinder")
    with pytest.raises(InputError, match="expected each method once"):
        resolve_list("vo,vo", "compare")


def test_the_compiled_engines_fly_the_options_of_each_entry():
    from pncag.sim.engine_checks import engine_arguments

    base = GuidanceConfig(safety_radius=1219.2, half_height=137.16, gain=FixedGain(3.5), weight=0.5)
    got = {name: engine_arguments(REGISTRY[name].options(base)) for name in ("pncag", "pncag-optimal", "pncag-horizontal")}
    assert (got["pncag"]["nav_constant"], got["pncag"]["weight"]) == (3.5, None)
    assert (got["pncag-optimal"]["nav_constant"], got["pncag-optimal"]["weight"]) == (None, 0.5)
    assert got["pncag-horizontal"]["avoidance_plane"] == "horizontal"
    assert {g["safety_radius"] for g in got.values()} == {1219.2} and {g["half_height"] for g in got.values()} == {137.16}
    with pytest.raises(InputError, match="pncag-direct flies on the NumPy loop"):
        engine_arguments(REGISTRY["pncag-direct"].options(base))


def _file(tmp_path, text):
    path = tmp_path / "methods.toml"
    path.write_text(text)
    return path


def test_a_method_file_gives_a_users_class_its_parameters_and_the_options(tmp_path):
    path = _file(tmp_path, '[methods.gentle]\nclass = "tests.policies.turn_right:TurnAt"\nparams = {accel_g = 0.25, trigger = 2}\n'
                           '[methods.firm]\nclass = "tests.policies.turn_right:TurnAt"\n')
    assert [m.name for m in read_method_file(path)] == ["gentle", "firm"]
    gentle = resolve("gentle", "compare").policy(GuidanceConfig(safety_radius=1500.0))
    firm = resolve("firm", "campaign").policy()
    assert gentle.accel == pytest.approx(0.25 * 9.80665) and gentle.trigger_m == 3000.0
    assert firm.accel == pytest.approx(9.80665) and firm.trigger_m == 5000.0
    with pytest.raises(InputError, match="cannot fly 'gentle'"):
        resolve("gentle", "batch")
    forget_added()
    with pytest.raises(InputError, match="expected one of"):
        resolve("gentle")


def test_a_variant_of_a_built_in_flies_on_its_compiled_engines(tmp_path):
    read_method_file(_file(tmp_path, '[methods.pncag-n4]\nbase = "pncag"\noptions = {nav_constant = 4.0}\n'
                                     '[methods.late]\nbase = "pncag-optimal"\noptions = {weight = 0.3, look_ahead = 40}\n'))
    n4, late = REGISTRY["pncag-n4"], REGISTRY["late"]
    # traffic and bluesky fly the table's methods by name: a variant flies on the engines of guidance options
    assert n4.engines == {"loop", "batch", "sampled"} and sorted(methods_for("batch"))[-1] == "pncag-optimal"
    assert "pncag-n4" in methods_for("batch") and "late" in methods_for("campaign")
    assert n4.options().gain == FixedGain(4.0)
    o = late.options(GuidanceConfig(weight=0.9))
    assert o.gain == PaperOptimalGain(0.3) and o.look_ahead == 40.0
    # the robust PNCAG's terms: the loop and the engine on sampled trajectories fly them, the batch engine not
    read_method_file(_file(tmp_path, '[methods.r1]\nbase = "pncag"\noptions = {time_constant = 2.0}\n'
                                     '[methods.slow]\nbase = "pncag-robust"\noptions = {time_constant = 9.0}\n'))
    for name in ("r1", "slow"):
        assert REGISTRY[name].engines == {"loop", "sampled"} and REGISTRY[name].traffic is None
    assert REGISTRY["r1"].options().time_constant == 2.0 and not REGISTRY["r1"].robust
    assert REGISTRY["slow"].options().time_constant == 9.0 and REGISTRY["slow"].options().one_sided
    with pytest.raises(InputError, match="pncag batch cannot fly 'r1'"):
        resolve("r1", "batch")
    # (R3), the side released: a variant's option, to its policy
    read_method_file(_file(tmp_path, '[methods.r3]\nbase = "pncag-robust"\noptions = {side_release = 0.25}\n'))
    assert REGISTRY["r3"].engines == {"loop", "sampled"} and REGISTRY["r3"].policy().side_release == 0.25
    assert REGISTRY["r3"].options().one_sided and REGISTRY["pncag"].policy().side_release == math.inf
    with pytest.raises(InputError, match="options: side_release: expected a fraction rho >= 0 of the law's radius"):
        read_method_file(_file(tmp_path, '[methods.r3x]\nbase = "pncag"\noptions = {side_release = -1}\n'))
    # (R4), the larger volume: a variant's option, to its policy; the batch engine flies the paper's law only
    read_method_file(_file(tmp_path, '[methods.r4]\nbase = "pncag"\noptions = {resolution_margin = 1.1}\n'))
    assert REGISTRY["r4"].engines == {"loop", "sampled"} and REGISTRY["r4"].policy().resolution_margin == 1.1
    with pytest.raises(InputError, match=r"options: resolution_margin: expected a factor in \[1, 2\], found 0.9"):
        read_method_file(_file(tmp_path, '[methods.r4x]\nbase = "pncag"\noptions = {resolution_margin = 0.9}\n'))
    # (R5): a variant's options, to its policy; a graze tolerance of 0 and false leave it out of pncag-robust
    read_method_file(_file(tmp_path, '[methods.r5]\nbase = "pncag"\noptions = {graze_tolerance = 0.02, '
                                     'reachable_side = true}\n'))
    r5 = REGISTRY["r5"].policy()
    assert REGISTRY["r5"].engines == {"loop", "sampled"} and (r5.graze_tolerance, r5.reachable_side) == (0.02, True)
    read_method_file(_file(tmp_path, '[methods.no-r5]\nbase = "pncag-robust"\noptions = {graze_tolerance = 0.0, '
                                     'reachable_side = false}\n'))
    no_r5 = REGISTRY["no-r5"].policy()
    assert (no_r5.graze_tolerance, no_r5.reachable_side, no_r5.resolution_margin) == (0.0, False, 1.05)
    # (R6): a variant's option, to its policy; false leaves it out of pncag-robust
    read_method_file(_file(tmp_path, '[methods.r6]\nbase = "pncag"\noptions = {union_fallback = true}\n'))
    assert REGISTRY["r6"].engines == {"loop", "sampled"} and REGISTRY["r6"].policy().union_fallback
    read_method_file(_file(tmp_path, '[methods.no-r6]\nbase = "pncag-robust"\noptions = {union_fallback = false}\n'))
    no_r6 = REGISTRY["no-r6"].policy()
    assert (no_r6.union_fallback, no_r6.graze_tolerance, no_r6.reachable_side) == (False, 0.01, True)


@pytest.mark.engine
def test_a_variant_flies_as_its_options_would(tmp_path, capsys):
    """``pncag-n4`` (a method file's variant) flown by ``pncag batch`` is ``pncag`` at ``--N 4``, not at N = 3."""
    path = _file(tmp_path, '[methods.pncag-n4]\nbase = "pncag"\noptions = {nav_constant = 4.0}\n')
    outs = []
    for argv in (["--method-file", str(path), "--method", "pncag-n4"], ["--N", "4"], []):
        assert main(["batch", "--n", "300", "--seed", "5", "--json", *argv]) == 0
        out = json.loads(capsys.readouterr().out)
        outs.append({k: v for k, v in out.items() if k not in ("elapsed_s", "encounter_steps_per_s")})
    assert outs[0] == outs[1]
    assert outs[0]["min_separation_p01_m"] != outs[2]["min_separation_p01_m"]


@pytest.mark.engine
def test_a_users_method_with_parameters_flies_in_compare_by_its_name(tmp_path, capsys):
    path = _file(tmp_path, '[methods.gentle]\nclass = "tests.policies.turn_right:TurnAt"\nparams = {accel_g = 0.25}\n'
                           '[methods.firm]\nclass = "tests.policies.turn_right:TurnAt"\nparams = {accel_g = 1.0}\n')
    assert main(["compare", "--n", "8", "--seed", "2", "--per-track", "1", "--method-file", str(path),
                 "--methods", "gentle,firm,pncag-horizontal", "--out", str(tmp_path / "out"), "--json"]) == 0
    rows = {r["method"]: r for r in json.loads(capsys.readouterr().out)}
    assert list(rows) == ["none", "gentle", "firm"]  # pncag-horizontal has no planar form: not in the generated set
    assert rows["firm"]["accel_integral_mean_mps"] > 2.0 * rows["gentle"]["accel_integral_mean_mps"]
    report = (tmp_path / "out" / "report.md").read_text()
    assert "| pncag-horizontal |" in report  # it flew the 3-D set
    assert "gentle" not in REGISTRY  # the run's methods left the table with it


@pytest.mark.engine
def test_a_campaign_flies_every_kind_of_entry(tmp_path):
    from pncag.experiments.campaign import CampaignConfig, run_campaign
    from pncag.scenarios.encounter_model import bundled_model

    path = _file(tmp_path, '[methods.gentle]\nclass = "tests.policies.turn_right:TurnAt"\nparams = {accel_g = 0.25}\n')
    cfg = CampaignConfig(model=str(bundled_model()), n=40, seed=3, methods=("none", "pncag-horizontal", "pncag-nearer",
                                                                              "gentle"), method_files=(str(path),))
    t = run_campaign(cfg).table
    assert list(dict.fromkeys(t["method"])) == ["none", "pncag-horizontal", "pncag-nearer", "gentle"]
    none = t[t["method"] == "none"]
    # `none` flies unequipped: its events are the unequipped ones, and it spends nothing
    np.testing.assert_array_equal(none["nmac"].to_numpy(), none["nmac_unequipped"].to_numpy())
    assert np.allclose(none["effort_mps"], 0.0)
    assert (t[t["method"] == "gentle"]["avoidance_entries"] > 0).any()


def test_methods_prints_the_table_with_a_files_methods(tmp_path, capsys):
    path = _file(tmp_path, '[methods.gentle]\nclass = "tests.policies.turn_right:TurnAt"\nsummary = "a gentle turn"\n')
    assert main(["methods", "--json", "--method-file", str(path)]) == 0
    rows = json.loads(capsys.readouterr().out)
    names = [r["name"] for r in rows]
    assert names[:len(REGISTRY)] == list(REGISTRY) and "gentle" in names
    pncag = rows[names.index("pncag")]
    assert pncag["engines"] == list(ENGINES) and pncag["dimensions"] == [2, 3]
    assert pncag["commands"] == ["compare", "campaign", "batch", "traffic", "bluesky"]
    assert rows[names.index("gentle")]["summary"] == "a gentle turn"
    assert main(["methods", "--command", "traffic"]) == 0
    text = capsys.readouterr().out
    assert [line.split(" | ")[0].strip("| ") for line in text.splitlines()[2:]] == [
        "none", "pncag", "pncag-robust", "mvp", "daidalus", "daidalus-pilot", "daidalus-cylinder"]
    assert method_table("bluesky")[-1]["name"] == "mvp"


def test_the_table_in_the_docs_is_the_commands(capsys):
    from pathlib import Path

    assert main(["methods"]) == 0
    printed = capsys.readouterr().out.strip().splitlines()
    docs = (Path(__file__).parents[2] / "docs" / "methods.md").read_text().splitlines()
    start = docs.index(printed[0])
    assert docs[start:start + len(printed)] == printed, "docs/methods.md: paste `pncag methods` again"


EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.mark.parametrize("name", ["robust-ablation.toml", "robust-tau.toml"])
def test_the_example_method_files_read_and_their_commands_name_their_methods(name):
    """Every variant of the example files reads, and the commands their comments give name only the file's
    methods and the built-ins."""
    text = (EXAMPLES / name).read_text()
    added = {m.name for m in read_method_file(EXAMPLES / name)}
    for listed in re.findall(r"--methods ([\w.,-]+)", text.replace("\\\n#", " ")):
        for method in listed.split(","):
            assert method in added or REGISTRY[method].origin == "built-in", (name, method)
    if name == "robust-ablation.toml":  # (R3): rho = 0.1 on the paper's law, and left out of pncag-robust
        latched, paper_r3 = REGISTRY["robust-no-r3"].policy(), REGISTRY["r3"].policy()
        assert (latched.side_release, latched.one_sided, latched.time_constant) == (math.inf, True, 3.0)
        assert (paper_r3.side_release, paper_r3.one_sided, paper_r3.time_constant) == (0.1, False, math.inf)
        no_margin = REGISTRY["robust-no-margin"].options()
        robust = REGISTRY["pncag-robust"].options()
        terms = ("time_constant", "one_sided", "side_release", "resolution_margin", "look_ahead")
        choice = ("graze_tolerance", "reachable_side", "union_fallback", "yield_rate")
        assert [getattr(no_margin, t) for t in terms + choice] == [getattr(robust, t) for t in terms + choice]
        # (R4): f = 1.05 on the paper's law, and left out of pncag-robust; rho and the one-plane variants as
        # they were chosen, without it
        assert REGISTRY["r4"].options().resolution_margin == robust.resolution_margin == 1.05
        assert not REGISTRY["r4"].options().one_sided
        no_r4 = REGISTRY["robust-no-r4"].options()
        assert no_r4.resolution_margin == 1.0 and [getattr(no_r4, t) for t in terms if t != "resolution_margin"] == [
            getattr(robust, t) for t in terms if t != "resolution_margin"]
        for name in ("robust-r3-inf", "robust-r3-0", "robust-r3-0.3", "robust-r3-0.6", "robust-horizontal",
                     "robust-vertical"):
            assert REGISTRY[name].options().resolution_margin == 1.0, name
        # (R5): on the paper's law alone, out of pncag-robust whole and by parts; (R4)'s sweep without it
        r5, no_r5 = REGISTRY["r5"].options(), REGISTRY["robust-no-r5"].options()
        assert (r5.graze_tolerance, r5.reachable_side, r5.one_sided) == (0.01, True, False)
        assert (no_r5.graze_tolerance, no_r5.reachable_side) == (0.0, False)
        assert [getattr(no_r5, t) for t in terms] == [getattr(robust, t) for t in terms]
        assert no_r5.union_fallback  # the method without (R5) alone
        assert REGISTRY["robust-no-graze"].options().graze_tolerance == 0.0
        assert REGISTRY["robust-no-graze"].options().reachable_side
        assert not REGISTRY["robust-no-reach"].options().reachable_side
        assert REGISTRY["robust-no-reach"].options().graze_tolerance == 0.01
        # epsilon and (R5)'s parts as they were chosen: without (R6)
        for name in ("robust-no-graze", "robust-no-reach", "robust-graze-0.003", "robust-graze-0.01",
                     "robust-graze-0.03", "robust-graze-0.1"):
            assert not REGISTRY[name].options().union_fallback, name
        assert REGISTRY["robust-graze-0.01"].options().graze_tolerance == robust.graze_tolerance
        for f in ("1.00", "1.03", "1.05", "1.08", "1.10"):
            o = REGISTRY[f"robust-r4-{f}"].options()
            assert (o.resolution_margin, o.graze_tolerance, o.reachable_side, o.union_fallback) == (
                float(f), 0.0, False, False), f
        # (R6): on the paper's law alone, and out of pncag-robust
        r6, no_r6 = REGISTRY["r6"].options(), REGISTRY["robust-no-r6"].options()
        assert (r6.union_fallback, r6.one_sided, r6.graze_tolerance) == (True, False, 0.0)
        assert not no_r6.union_fallback and [getattr(no_r6, t) for t in terms + choice[:2]] == [
            getattr(robust, t) for t in terms + choice[:2]]
        # (R7): on the paper's law alone, out of pncag-robust, and its sweep
        r7, no_r7 = REGISTRY["r7"].options(), REGISTRY["robust-no-r7"].options()
        assert (r7.yield_rate, r7.one_sided, r7.union_fallback) == (0.003, False, False)
        assert no_r7.yield_rate == math.inf and [getattr(no_r7, t) for t in terms + choice[:3]] == [
            getattr(robust, t) for t in terms + choice[:3]]
        for rate in ("0.001", "0.01", "0.03"):
            o = REGISTRY[f"robust-yield-{rate}"].options()
            assert o.yield_rate == float(rate) and o.union_fallback, rate
        # (R8): out of pncag-robust, and out of the one-plane variant as the method was then
        no_r8 = REGISTRY["robust-no-r8"].options()
        assert robust.reachable_sense and not no_r8.reachable_sense
        assert [getattr(no_r8, t) for t in terms + choice] == [getattr(robust, t) for t in terms + choice]
        assert not REGISTRY["robust-vertical"].options().reachable_sense
    else:  # tau as it was chosen: without (R3) and (R4)
        assert all(REGISTRY[f"tau-{t}"].policy().side_release == math.inf for t in (1, 2, 3, 5, 10))
        assert all(REGISTRY[f"tau-{t}"].policy().resolution_margin == 1.0 for t in (1, 2, 3, 5, 10))
