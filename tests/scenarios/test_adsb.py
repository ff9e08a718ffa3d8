"""Recorded tracks: the bundled fixture, the three formats, every rejected file, and collision courses."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pncag.scenarios.adsb import (
    TrackFileError,
    bundled_tracks_path,
    read_tracks,
    recorded_encounters,
)
from pncag.policies import make_policy
from pncag.sim.loop import simulate

SHARED = Path(__file__).resolve().parents[3] / "shared" / "data" / "adsb" / "calfire.json.gz"


@pytest.fixture(scope="module")
def fixture_frame():
    return pd.read_csv(bundled_tracks_path(), dtype={"icao24": str})


def test_bundled_fixture_loads_with_its_provenance():
    tracks = read_tracks(bundled_tracks_path())
    assert sorted(t.callsign for t in tracks) == ["T71", "T72", "T73", "T74", "T82"]
    assert sum(len(t.t) for t in tracks) == 216
    readme = (bundled_tracks_path().parent / "README.md").read_text()
    assert "d831b3439ce1c18b92e1e66789c5437aa6c7104762e628e9fd632a98471495ab" in readme
    for t in tracks:
        assert np.all(np.diff(t.t) > 0) and np.all(np.diff(t.t) <= 60.0)
        # tankers fly 100-200 kt: the mean speed along the converted track is in range
        step = np.hypot(*np.diff(t.position, axis=0).T) / np.diff(t.t)
        assert 30.0 < np.median(step) < 110.0


def test_enu_offsets_match_spherical_distance_and_bearing(fixture_frame):
    """Independent check of the geodesy: ENU offsets between reports against the haversine distance and the
    initial bearing on a sphere (accurate to about 0.5 % at these latitudes)."""
    tracks = {t.name: t for t in read_tracks(bundled_tracks_path())}
    for name, t in tracks.items():
        df = fixture_frame[fixture_frame["flight_id"] == name]
        lat, lon = np.radians(df["latitude"].to_numpy()), np.radians(df["longitude"].to_numpy())
        dlat, dlon = np.diff(lat), np.diff(lon)
        hav = np.sin(dlat / 2) ** 2 + np.cos(lat[:-1]) * np.cos(lat[1:]) * np.sin(dlon / 2) ** 2
        dist = 2 * 6371008.8 * np.arcsin(np.sqrt(hav))
        bearing = np.arctan2(np.sin(dlon) * np.cos(lat[1:]),
                             np.cos(lat[:-1]) * np.sin(lat[1:]) - np.sin(lat[:-1]) * np.cos(lat[1:]) * np.cos(dlon))
        step = np.diff(t.position, axis=0)
        moved = dist > 100.0
        np.testing.assert_allclose(np.hypot(*step.T)[moved], dist[moved], rtol=6e-3)
        enu_bearing = np.arctan2(step[:, 0], step[:, 1])  # clockwise from north
        diff = np.angle(np.exp(1j * (enu_bearing - bearing)))[moved]
        assert np.max(np.abs(diff)) < np.radians(0.5)


@pytest.mark.skipif(not SHARED.is_file(), reason="needs ../shared/data (this test uses the shared ADS-B file)")
def test_the_whole_recorded_file_reads_when_split_at_gaps():
    with pytest.raises(TrackFileError, match=r"calfire.json.gz: row \d+, column 'timestamp'.*gap of"):
        read_tracks(SHARED)
    tracks = read_tracks(SHARED, split_at_gaps=True)
    assert len(tracks) > 100


@pytest.mark.parametrize("fmt", ["csv", "parquet", "json", "json.gz"])
def test_formats_read_alike(tmp_path, fixture_frame, fmt):
    path = tmp_path / f"tracks.{fmt}"
    if fmt == "csv":
        fixture_frame.to_csv(path, index=False)
    elif fmt == "parquet":
        fixture_frame.assign(timestamp=pd.to_datetime(fixture_frame["timestamp"])).to_parquet(path)
    else:
        fixture_frame.assign(timestamp=pd.to_datetime(fixture_frame["timestamp"])).to_json(
            path, orient="records", date_format="iso", compression="gzip" if fmt.endswith("gz") else None)
    got = read_tracks(path)
    want = read_tracks(bundled_tracks_path())
    assert [t.name for t in got] == [t.name for t in want]
    for a, b in zip(got, want):
        np.testing.assert_allclose(a.t, b.t)
        np.testing.assert_allclose(a.position, b.position, atol=1e-6)


def _write(tmp_path, df, name="bad.csv"):
    path = tmp_path / name
    df.to_csv(path, index=False)
    return path


def test_rejections_name_the_file_row_and_column(tmp_path, fixture_frame):
    df = fixture_frame
    cases = [
        (df.drop(columns=["latitude"]), r"bad.csv: column 'latitude' is missing"),
        (df.assign(longitude=df["longitude"].where(df.index != 7)), r"bad.csv: row 8, column 'longitude': expected a value"),
        (df.assign(latitude=df["latitude"].where(df.index != 3, 95.0)), r"row 4, column 'latitude': expected degrees in \[-90, 90\]"),
        (df.assign(timestamp=df["timestamp"].where(df.index != 5, "yesterday")), r"row 6, column 'timestamp': expected a date and time"),
        (pd.concat([df.iloc[:10], df.iloc[[9]], df.iloc[10:]]), r"row 11, column 'timestamp'.*a duplicate of row 10"),
        (pd.concat([df.iloc[:10], df.iloc[[9]].assign(latitude=df["latitude"].iloc[9] + 0.01), df.iloc[10:]]),
         r"row 11, column 'timestamp'.*a contradiction of \(another position at the same time\) row 10"),
        (df.drop(index=range(3, 8)), r"row 4, column 'timestamp': expected at most 60 s .* found a gap of"),
        (df.iloc[:0], r"found an empty table"),
    ]
    for frame, pattern in cases:
        with pytest.raises(TrackFileError, match=pattern):
            read_tracks(_write(tmp_path, frame))
    with pytest.raises(TrackFileError, match="no such file"):
        read_tracks(tmp_path / "missing.csv")
    with pytest.raises(TrackFileError, match=r"expected a \.csv, \.parquet"):
        read_tracks(_write(tmp_path, df, "tracks.txt"))


def test_recorded_encounters_are_collision_courses_and_reproducible():
    tracks = read_tracks(bundled_tracks_path())
    a = recorded_encounters(tracks, np.random.default_rng(3), per_track=4)
    b = recorded_encounters(tracks, np.random.default_rng(3), per_track=4)
    assert len(a) == 20
    np.testing.assert_array_equal(a.ownship_position, b.ownship_position)
    # flown unmitigated, the ownship meets the recorded aircraft at t_collision
    res = simulate(make_policy("none"), a.ownship_position, a.ownship_velocity, a.goal, a.intruders)
    assert np.all(res.min_separation < 1.0)
    np.testing.assert_allclose(res.t_min_separation, a.t_collision, atol=0.05)
    # the intruder's velocity is not constant over the encounter
    v0 = a.intruders.state(0.0)[1]
    v1 = a.intruders.state(90.0)[1]
    assert np.median(np.hypot(*(v1 - v0).T)) > 5.0


def _same_tracks(a, b):
    assert [t.name for t in a] == [t.name for t in b]
    for x, y in zip(a, b):
        np.testing.assert_allclose(x.t, y.t, atol=1e-6)
        np.testing.assert_allclose(x.position, y.position, atol=1e-6)


def test_reports_out_of_time_order_are_sorted_and_counted(tmp_path, fixture_frame):
    df = fixture_frame
    shuffled = pd.concat([df.iloc[:10], df.iloc[[12]], df.iloc[10:12], df.iloc[13:]])
    notes = []
    _same_tracks(read_tracks(_write(tmp_path, shuffled), notes=notes.append), read_tracks(_write(tmp_path, df)))
    assert notes == [
        # the fixture's one hop of more than 1,000 m/s (a real ADS-B position jump), kept and said
        f"{tmp_path / 'bad.csv'}: 1 reports in 1 tracks imply more than 1000 m/s from the previous report (the first: "
        "row 181, 1196 m/s, track T72_139); kept, as recorded",
        f"{tmp_path / 'bad.csv'}: put 3 reports back in time order within their aircraft's track",
    ]
    # an export grouped by flight, its blocks in the wrong order, reads the same
    blocks = [g for _, g in df.groupby("flight_id", sort=False)][::-1]
    _same_tracks(sorted(read_tracks(_write(tmp_path, pd.concat(blocks))), key=lambda t: t.name),
                 sorted(read_tracks(_write(tmp_path, df)), key=lambda t: t.name))


@pytest.mark.parametrize("unit, scale", [("s", 1), ("ms", 1_000), ("us", 1_000_000)])
def test_epoch_timestamps_are_read_in_the_unit_their_magnitude_gives(tmp_path, fixture_frame, unit, scale):
    df = fixture_frame
    utc = pd.to_datetime(df["timestamp"], utc=True, format="mixed")
    epoch = (utc - pd.Timestamp("1970-01-01", tz="UTC")) // pd.Timedelta("1s") * scale  # whole seconds, in the unit
    notes = []
    tracks = read_tracks(_write(tmp_path, df.assign(timestamp=epoch)), notes=notes.append)
    names = {"s": "seconds", "ms": "milliseconds", "us": "microseconds"}
    assert notes[0].endswith(f"numeric timestamps read as epoch {names[unit]}")
    _same_tracks(tracks, read_tracks(_write(tmp_path, df)))


def test_mixed_time_zone_offsets_are_converted_to_utc(tmp_path, fixture_frame):
    df = fixture_frame
    utc = pd.to_datetime(df["timestamp"], utc=True, format="mixed")
    shifted = [(ts.tz_convert("Etc/GMT+7") if i % 2 else ts).isoformat() for i, ts in enumerate(utc)]
    _same_tracks(read_tracks(_write(tmp_path, df.assign(timestamp=shifted))), read_tracks(_write(tmp_path, df)))


def test_a_track_source_checks_its_options_where_it_is_made():
    from pncag.scenarios.adsb import MAX_PER_TRACK, TrackSource, bundled_tracks_path

    assert TrackSource().file == bundled_tracks_path() and TrackSource("a.csv").file.name == "a.csv"
    with pytest.raises(ValueError, match=f"per_track: expected at most {MAX_PER_TRACK} encounters.*found {MAX_PER_TRACK + 1}"):
        TrackSource(per_track=MAX_PER_TRACK + 1)
    with pytest.raises(ValueError, match="max_gap_s: expected a time > 0 s, found -1"):
        TrackSource(max_gap_s=-1)
    with pytest.raises(ValueError, match="time_unit: expected one of s, ms, us, ns, found 'min'"):
        TrackSource(time_unit="min")
    # read with its options: the same tracks as read_tracks with them
    source = TrackSource(split_at_gaps=True, max_gap_s=30.0)
    direct = read_tracks(bundled_tracks_path(), split_at_gaps=True, max_gap_s=30.0)
    assert [t.name for t in source.read()] == [t.name for t in direct]
    assert len(direct) > len(read_tracks(bundled_tracks_path(), split_at_gaps=True))  # the options were passed
