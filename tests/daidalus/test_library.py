"""NASA DAIDALUS (uses ../shared/vendor/daidalus): the jar built and found, and the wrapper against DAIDALUS's
own example applications (DaidalusAlerting, DaidalusBatch) on states and files the tests write; our DO-365
well-clear test against DAIDALUS's WCV_TAUMOD."""

import csv
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest

from pncag.daidalus import Daidalus
from pncag.daidalus import build
from pncag.daidalus.build import DaidalusMissing, daidalus_jar, find_source

pytestmark = pytest.mark.slow

CONF = Path(__file__).resolve().parents[3] / "shared" / "vendor" / "daidalus" / "Configurations" / "DO_365B_no_SUM.conf"


@pytest.fixture(scope="module")
def examples(tmp_path_factory):
    """DAIDALUS's file-driven example applications, DaidalusAlerting and DaidalusBatch, compiled against the
    jar."""
    out = tmp_path_factory.mktemp("examples")
    src = find_source() / "src"
    subprocess.run(["javac", "-nowarn", "-cp", str(daidalus_jar()), "-d", str(out),
                    *(str(src / f"{n}.java") for n in ("DaidalusAlerting", "DaidalusBatch", "DaidalusProcessor"))],
                   check=True)
    return out


def _states(rng, n_times=12):
    """An ownship and two intruders on straight lines, sampled every 2 s: ENU metres, m/s."""
    own_p, own_v = np.array([0.0, 0.0, 3000.0]), np.array([0.0, 110.0, 0.0])
    intr = []
    for _ in range(2):
        t_cpa = rng.uniform(30.0, 70.0)
        miss = rng.uniform(-800.0, 800.0, 3) * np.array([1.0, 1.0, 0.2])
        v = rng.uniform(-150.0, 150.0, 3) * np.array([1.0, 1.0, 0.05])
        intr.append((own_p + own_v * t_cpa + miss - v * t_cpa, v))
    rows = []
    for k in range(n_times):
        t = 2.0 * k
        rows.append(("own", own_p + own_v * t, own_v, t))
        for j, (p, v) in enumerate(intr):
            rows.append((f"i{j}", p + v * t, v, t))
    return rows


def _write_daa(path, rows):
    lines = ["NAME, sx, sy, sz, vx, vy, vz, time", "[none], [m], [m], [m], [m/s], [m/s], [m/s], [s]"]
    lines += [", ".join([n, *(repr(float(x)) for x in (*p, *v, t))]) for n, p, v, t in rows]
    path.write_text("\n".join(lines) + "\n")


@pytest.mark.parametrize("seed", range(5))
def test_alert_levels_and_times_are_daidalus_alertings(tmp_path, examples, seed):
    rows = _states(np.random.default_rng(seed))
    _write_daa(tmp_path / "enc.daa", rows)
    subprocess.run(["java", "-cp", f"{daidalus_jar()}:{examples}", "DaidalusAlerting", "--conf", str(CONF),
                    "--precision", "10", "--output", str(tmp_path / "out.csv"), str(tmp_path / "enc.daa")],
                   check=True, capture_output=True)
    with open(tmp_path / "out.csv") as f:
        table = list(csv.reader(f))[2:]
    expected = {(float(r[0]), r[2].strip()): (int(r[4]), float(r[6])) for r in table}
    daa = Daidalus(CONF)
    got = {}
    for t in sorted({r[3] for r in rows}):
        at = [r for r in rows if r[3] == t]
        daa.set_ownship(at[0][1], at[0][2], t, "own")
        for name, p, v, _ in at[1:]:
            i = daa.add_traffic(p, v, t, name)
            got[(t, name)] = (daa.alert_level(i), daa.time_to_violation(i))
    assert set(got) == set(expected)
    for key in expected:
        assert got[key][0] == expected[key][0], key
        assert got[key][1] == pytest.approx(expected[key][1], abs=1e-6), key
    assert any(level >= 2 for level, _ in got.values())  # the draw has conflicts


_TO_SI = {"deg": np.pi / 180.0, "knot": 1852.0 / 3600.0, "fpm": 0.3048 / 60.0, "ft": 0.3048, "nmi": 1852.0, "s": 1.0}
_HEADINGS = {"Horizontal Direction Bands:": "direction", "Horizontal Speed Bands:": "horizontal_speed",
             "Vertical Speed Bands:": "vertical_speed", "Altitude Bands:": "altitude"}


def _batch_bands(text):
    """DaidalusBatch's printed bands: {time: {dimension: [(low, high, region)]}} in SI units, and under
    "recovery" {dimension: (time to recovery, horizontal distance, vertical distance, n factor)}."""
    import re

    out, time, dim = {}, None, None
    band = re.compile(r"^\s+\[(\S+) \[(\w+)\], (\S+) \[(\w+)\]\] (\w+)$")
    recovery = re.compile(r"^Recovery Information for (.+ Bands):$")
    value = re.compile(r"^  (Time to Recovery|Recovery Horizontal Distance|Recovery Vertical Distance): (\S+) \[(\w+)\]$")
    lines = text.splitlines()
    for k, line in enumerate(lines):
        if line.startswith("Time: "):
            time = float(line.split()[1])
            out[time] = {"recovery": {}}
            dim = None
        elif recovery.match(line):
            values = [value.match(q) for q in lines[k + 1:k + 4]]
            n_factor = lines[k + 4]
            assert all(values) and n_factor.startswith("  Recovery N Factor: "), lines[k:k + 5]
            out[time]["recovery"][_HEADINGS[recovery.match(line).group(1) + ":"]] = (
                *(float(m.group(2)) * _TO_SI[m.group(3)] for m in values), int(n_factor.split(": ")[1]))
            dim = None
        elif line in _HEADINGS:
            dim = _HEADINGS[line]
            out[time][dim] = []
        elif dim is not None and band.match(line):
            lo, ulo, hi, uhi, region = band.match(line).groups()
            out[time][dim].append((float(lo) * _TO_SI[ulo], float(hi) * _TO_SI[uhi], region))
        else:
            dim = None
    return out


@pytest.mark.parametrize("seed", range(5))
def test_bands_are_daidalus_batchs(tmp_path, examples, seed):
    rows = _states(np.random.default_rng(seed))
    _write_daa(tmp_path / "enc.daa", rows)
    done = subprocess.run(["java", "-cp", f"{daidalus_jar()}:{examples}", "DaidalusBatch", "--conf", str(CONF),
                           "--precision", "10", str(tmp_path / "enc.daa")], check=True, capture_output=True, text=True)
    expected = _batch_bands(done.stdout)
    daa = Daidalus(CONF)
    regions, recovered = set(), set()
    for t in sorted({r[3] for r in rows}):
        at = [r for r in rows if r[3] == t]
        daa.set_ownship(at[0][1], at[0][2], t, "own")
        for name, p, v, _ in at[1:]:
            daa.add_traffic(p, v, t, name)
        got = daa.bands()
        for dim, (ttr, dh, dv, nf) in expected[t].pop("recovery").items():
            mine = got.recovery[dim]
            # DaidalusBatch prints the recovery information to 6 significant digits
            np.testing.assert_allclose([mine.time_to_recovery, mine.horizontal_distance, mine.vertical_distance],
                                       [ttr, dh, dv], rtol=1e-5, err_msg=f"{t} {dim} recovery")
            assert mine.n_factor == nf, (t, dim)
            recovered |= {dim} if math.isfinite(ttr) else set()
        for dim, bands in expected[t].items():
            mine = getattr(got, dim)
            assert [b.region for b in mine] == [b[2] for b in bands], (t, dim)
            np.testing.assert_allclose([(b.low, b.high) for b in mine], [b[:2] for b in bands], rtol=1e-9,
                                       atol=1e-9, err_msg=f"{t} {dim}")
            regions |= {b.region for b in mine}
    assert regions & {"MID", "NEAR", "RECOVERY"}  # the draw has conflicts to band
    assert recovered  # and some recovery information to compare


def _threshold_pairs(rng, n):
    """Relative states drawn to sit at and near DO-365's thresholds: horizontal range near DMOD, tau_mod near
    35 s, HMD near DMOD, vertical separation near ZTHR, each within about half a per cent (and some exactly on the
    range and vertical thresholds), and the rest uniform."""
    from pncag.core.constants import DMOD, TAU_MOD_STAR, ZTHR

    near = lambda x, spread: x * (1.0 + spread * rng.standard_normal(n))  # noqa: E731
    kind = rng.integers(0, 5, n)
    speed = rng.uniform(1.0, 400.0, n)
    bearing = rng.uniform(0.0, 2 * np.pi, n)
    hmd = np.where(kind == 2, near(DMOD, 0.005), rng.uniform(0.0, 3.0 * DMOD, n))
    tau = np.where(kind == 1, near(TAU_MOD_STAR, 0.005), rng.uniform(-60.0, 120.0, n))
    # along-track distance from the tau_mod that is wanted: (R^2 - DMOD^2) = tau * (r . v), with
    # r = a u + hmd n, r . v = a |v| (u the unit relative velocity, closing for a > 0)
    a = np.where(kind == 0, 0.0, tau * speed / 2 + np.sqrt((tau * speed / 2) ** 2 + np.maximum(DMOD**2 - hmd**2, 0)))
    u = np.stack([np.cos(bearing), np.sin(bearing)], 1)
    nrm = np.stack([-u[:, 1], u[:, 0]], 1)
    r_h = a[:, None] * u + hmd[:, None] * nrm
    r_h = np.where((kind == 0)[:, None], near(DMOD, 0.005)[:, None] * u, r_h)
    r_h = np.where((kind == 4)[:, None], np.column_stack([np.full(n, DMOD), np.zeros(n)]), r_h)  # on the circle
    v_rel = speed[:, None] * u  # ownship minus intruder: closing when r . v_rel > 0
    dz = np.where(kind == 3, near(ZTHR, 0.005) * rng.choice([-1.0, 1.0], n), rng.uniform(-3 * ZTHR, 3 * ZTHR, n))
    dz = np.where(kind == 4, ZTHR * rng.choice([-1.0, 1.0], n), dz)  # on the vertical threshold
    vz = rng.uniform(-30.0, 30.0, n)
    return np.column_stack([r_h, dz]), np.column_stack([v_rel, vz])


def _margins(r, v_rel):
    """Each pair's relative distance to each threshold of DO-365 well clear, from the definitions: range to
    DMOD, tau_mod to tau*, HMD to HMD*, r . v to 0 (closing), |dz| to ZTHR."""
    from pncag.core.constants import DMOD, HMD_STAR, TAU_MOD_STAR, ZTHR

    R2 = np.sum(r[:, :2] ** 2, axis=1)
    dot = np.sum(r[:, :2] * v_rel[:, :2], axis=1)
    w2 = np.sum(v_rel[:, :2] ** 2, axis=1)
    cross = r[:, 0] * v_rel[:, 1] - r[:, 1] * v_rel[:, 0]
    return {"range": R2 / DMOD**2 - 1.0, "tau_mod": (R2 - DMOD**2 - TAU_MOD_STAR * dot) / np.where(dot != 0.0, TAU_MOD_STAR * np.abs(dot), np.inf),
            "hmd": (cross**2 - HMD_STAR**2 * w2) / (HMD_STAR**2 * w2), "closing": dot / np.sqrt(R2 * w2),
            "vertical": np.abs(r[:, 2]) / ZTHR - 1.0}


REFEREE = """
import gov.nasa.larcfm.ACCoRD.*;
import gov.nasa.larcfm.Util.*;
import java.nio.*;
import java.nio.file.*;

/** DO-365 well clear by DAIDALUS's WCV_TAUMOD on pairs read from a file of doubles (sx sy sz vx vy vz: the
 *  ownship minus the intruder); writes three bytes a pair: horizontal, vertical, both. */
public class Referee {
    public static void main(String[] a) throws Exception {
        WCVTable table = new WCVTable(Double.parseDouble(a[0]), Double.parseDouble(a[1]), Double.parseDouble(a[2]), 0.0);
        WCV_TAUMOD wcv = new WCV_TAUMOD("referee", table);
        ByteBuffer in = ByteBuffer.wrap(Files.readAllBytes(Paths.get(a[3]))).order(ByteOrder.LITTLE_ENDIAN);
        int n = in.remaining() / 48;
        byte[] out = new byte[3 * n];
        for (int i = 0; i < n; i++) {
            Vect3 s = new Vect3(in.getDouble(), in.getDouble(), in.getDouble());
            Vect3 v = new Vect3(in.getDouble(), in.getDouble(), in.getDouble());
            out[3 * i] = (byte) (wcv.horizontal_WCV(s.vect2(), v.vect2()) ? 1 : 0);
            out[3 * i + 1] = (byte) (wcv.getWCVVertical().vertical_WCV(table.getZTHR(), 0.0, s.z, v.z) ? 1 : 0);
            out[3 * i + 2] = (byte) (wcv.violation(s, v, Vect3.ZERO, Vect3.ZERO) ? 1 : 0);
        }
        Files.write(Paths.get(a[4]), out);
    }
}
"""


@pytest.fixture(scope="module")
def referee(tmp_path_factory):
    """``judge(rel)``: WCV_TAUMOD's (horizontal, vertical, both) of each relative state (ownship minus intruder:
    sx sy sz vx vy vz), by :data:`REFEREE` compiled against the jar."""
    from pncag.core.constants import DMOD, TAU_MOD_STAR, ZTHR

    out = tmp_path_factory.mktemp("referee")
    (out / "Referee.java").write_text(REFEREE)
    subprocess.run(["javac", "-nowarn", "-cp", str(daidalus_jar()), "-d", str(out), str(out / "Referee.java")],
                   check=True)

    def judge(rel):
        np.ascontiguousarray(rel, dtype="<f8").tofile(out / "pairs.bin")
        subprocess.run(["java", "-cp", f"{daidalus_jar()}:{out}", "Referee", repr(DMOD), repr(ZTHR),
                        repr(TAU_MOD_STAR), str(out / "pairs.bin"), str(out / "wcv.bin")], check=True)
        return np.fromfile(out / "wcv.bin", dtype=np.uint8).reshape(-1, 3).astype(bool)

    return judge


def test_our_well_clear_is_daidalus_wcv_taumod_on_a_million_pairs(referee):
    """10^6 relative states, dense at every threshold: our horizontal, vertical and combined tests against
    WCV_TAUMOD's (the DO-365 table, TCOA 0), run by a small Java program the test compiles. Every
    disagreement must be a tie, a pair within 1e-9 (relative) of a threshold; the ties are counted."""
    from pncag.core.constants import ZTHR
    from pncag.metrics import horizontal_well_clear_violation, well_clear_violation

    n = 1_000_000
    r, v_rel = _threshold_pairs(np.random.default_rng(2027), n)
    theirs = referee(np.column_stack([-r, v_rel]))  # DAIDALUS's s and v: the ownship minus the intruder
    margins = _margins(r, v_rel)
    # dense: at least 10^4 pairs within 0.1 % of each threshold, and the exact ones on the range and vertical
    for name in ("range", "tau_mod", "hmd", "vertical"):
        assert np.sum(np.abs(margins[name]) < 1e-3) > 10_000, name
    tie = np.zeros(n, dtype=bool)
    for m in margins.values():
        tie |= np.abs(m) <= 1e-9
    assert tie.sum() > 100_000  # the exact ones at least (a fifth of the draw)
    ours = {"horizontal": horizontal_well_clear_violation(r[:, :2], v_rel[:, :2]),
            "vertical": np.abs(r[:, 2]) <= ZTHR, "both": well_clear_violation(r, v_rel)}
    for k, (name, mine) in enumerate(ours.items()):
        differ = mine != theirs[:, k]
        assert mine.mean() > 0.1 and (~mine).mean() > 0.1, name
        assert not np.any(differ & ~tie), (name, np.flatnonzero(differ & ~tie)[:5])
        if name == "both":  # WCV_TAUMOD.violation is open where a pair sits on DMOD and ZTHR at once
            corner = (np.abs(margins["range"]) <= 1e-9) & (np.abs(margins["vertical"]) <= 1e-9)
            assert np.all(corner[differ]) and np.all(mine[differ] & ~theirs[differ, k])
        else:
            assert not differ.any(), name
        on = {m: int(np.sum(differ & (np.abs(x) <= 1e-9))) for m, x in margins.items()}
        print(f"{name}: {n:,} pairs, {int(differ.sum()):,} disagreements, all among the {int(tie.sum()):,} ties "
              f"(disagreements within 1e-9 of each threshold: {on})")


def test_the_jar_is_built_once_per_source_outside_the_checkout(tmp_path, monkeypatch):
    import shutil as sh

    tree = tmp_path / "daidalus"
    sh.copytree(find_source(), tree / "Java")
    before = sorted(p.relative_to(tree) for p in tree.rglob("*"))
    monkeypatch.setenv("PNCAG_DAIDALUS", str(tree))
    monkeypatch.setenv("PNCAG_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.delenv("PNCAG_DAIDALUS_JAR", raising=False)
    jar = daidalus_jar()
    assert jar.parent == tmp_path / "cache" / "daidalus" and jar.name.startswith("DAIDALUS-2.0.4-")
    assert sorted(p.relative_to(tree) for p in tree.rglob("*")) == before  # nothing written into the checkout
    import zipfile

    names = zipfile.ZipFile(jar).namelist()
    assert "gov/nasa/larcfm/ACCoRD/Daidalus.class" in names and "META-INF/MANIFEST.MF" in names
    stamp = jar.stat().st_mtime_ns
    assert daidalus_jar() == jar and jar.stat().st_mtime_ns == stamp  # found again, not rebuilt
    util = tree / "Java" / "src" / "gov" / "nasa" / "larcfm" / "Util" / "Units.java"
    util.write_text(util.read_text() + "\n// a local change\n")
    assert daidalus_jar() != jar  # a changed checkout builds anew
    monkeypatch.setenv("PNCAG_DAIDALUS_JAR", str(jar))
    assert daidalus_jar() == jar


def test_without_a_jar_a_jdk_or_a_checkout_the_error_says_what_to_do(tmp_path, monkeypatch):
    checkout = find_source().parent
    monkeypatch.setenv("PNCAG_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setenv("PNCAG_DAIDALUS_JAR", str(tmp_path / "missing.jar"))
    with pytest.raises(DaidalusMissing, match=r"PNCAG_DAIDALUS_JAR: expected a DAIDALUS jar, found no such file .*missing.jar"):
        daidalus_jar()
    monkeypatch.delenv("PNCAG_DAIDALUS_JAR")
    monkeypatch.setenv("PNCAG_DAIDALUS", str(tmp_path))
    with pytest.raises(DaidalusMissing, match="PNCAG_DAIDALUS: expected a DAIDALUS checkout"):
        daidalus_jar()
    monkeypatch.setenv("PNCAG_DAIDALUS", str(checkout))
    monkeypatch.setattr(build.shutil, "which", lambda name: None)
    with pytest.raises(DaidalusMissing, match=r"expected a Java compiler \(javac, JDK 11 or later\) on PATH.*"
                                              r"PNCAG_DAIDALUS_JAR"):
        daidalus_jar()
    monkeypatch.delenv("PNCAG_DAIDALUS")
    monkeypatch.setattr(build, "VENDORED", tmp_path / "nowhere")
    with pytest.raises(DaidalusMissing, match="expected a DAIDALUS jar or checkout, found neither; set "
                                              "PNCAG_DAIDALUS_JAR"):
        daidalus_jar()


def test_the_default_configuration_is_do_365b_without_sum():
    # set_DO_365B(true, false) and Configurations/DO_365B_no_SUM.conf: the same alerts and bands
    rng = np.random.default_rng(7)
    rows = _states(rng, n_times=6)
    a, b = Daidalus(), Daidalus(CONF)
    for t in sorted({r[3] for r in rows}):
        at = [r for r in rows if r[3] == t]
        for d in (a, b):
            d.set_ownship(at[0][1], at[0][2], t, "own")
            for name, p, v, _ in at[1:]:
                d.add_traffic(p, v, t, name)
        assert [a.alert_level(i) for i in (1, 2)] == [b.alert_level(i) for i in (1, 2)]
        assert repr(a.bands()) == repr(b.bands())  # (NaN where there is no recovery: repr compares it)


def test_bad_states_and_files_are_named(tmp_path):
    d = Daidalus()
    with pytest.raises(ValueError, match=r"position: expected 3 finite numbers \(east, north, up\)"):
        d.set_ownship([0.0, 0.0], [0.0, 100.0, 0.0])
    with pytest.raises(ValueError, match="configuration: expected a DAIDALUS configuration file, found no such file"):
        Daidalus(tmp_path / "none.conf")


@pytest.mark.engine
def test_daidalus_recomputes_a_campaigns_losses_of_well_clear(referee):
    """A campaign of 4,000 cor_v1 encounters (MVP, flown on the NumPy loop, which records its states, where a
    chunk's ``results`` are asked for): at every
    sample of every encounter DAIDALUS's WCV_TAUMOD (the program above) judges well clear again; the losses
    and the time of the first loss it finds are the campaign's own columns ``lowc`` and ``lowc_time_s``."""
    from pncag.experiments.campaign.config import CampaignConfig
    from pncag.experiments.campaign.fly import fly_chunk
    from pncag.scenarios.encounter_model import read_model

    path = Path(__file__).resolve().parents[2] / "src" / "pncag" / "data" / "encounter-models" / "cor_v1.txt"
    cfg = CampaignConfig(model=path, n=4_000, seed=41, methods=("mvp",), surveillance=("perfect",))
    model = read_model(path)
    losses = ties = 0
    for start in range(0, cfg.n, 2_000):
        results = []
        table = fly_chunk(cfg, model, start, 2_000, results=results)
        ((_, _, r),) = results
        tr = r.trajectories
        assert tr is not None and len(tr.index) == 2_000
        s = tr.state  # (k, n, 12): p, v, p_T, v_T
        live = np.all(np.isfinite(s), axis=2)
        rel = np.concatenate([s[..., 0:3] - s[..., 6:9], s[..., 3:6] - s[..., 9:12]], axis=2)[live]
        both = np.zeros(live.shape, dtype=bool)
        both[live] = referee(rel)[:, 2]
        with np.errstate(invalid="ignore", divide="ignore"):
            margins = _margins(-rel[:, :3], rel[:, 3:])
        ties += int(sum(np.sum(np.abs(m) <= 1e-9) for m in margins.values()))
        lost = both.any(axis=1)
        first = np.where(lost, tr.t[np.argmax(both, axis=1)], np.nan)
        np.testing.assert_array_equal(lost, table["lowc"].to_numpy())
        np.testing.assert_array_equal(first, table["lowc_time_s"].to_numpy())
        losses += int(lost.sum())
    assert losses > 500  # losses to judge
    # MVP resolves to a miss distance of R_P = DMOD = HMD*, so some of its samples sit on that threshold
    print(f"{cfg.n:,} encounters, {losses:,} losses of well clear, the same and at the same times by WCV_TAUMOD; "
          f"{ties:,} samples within 1e-9 of a threshold, none judged otherwise")
