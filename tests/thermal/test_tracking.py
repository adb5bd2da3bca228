"""Tracks by position on the sea, and the lower alert threshold for people (6.5)."""

from seacam.thermal.pipeline import PipelineConfig, track

CLASSES = ["boat", "person", "buoy", "pallet"]


def detection(k, north_m, east_m, p):
    # 1e-5 deg of latitude is 1.11 m
    return {"frame": f"f{k}", "time_s": k / 9.0, "lat_deg": 63.44 + north_m / 111_300.0,
            "lon_deg": 10.35 + east_m / 49_800.0, **{f"p_{c}": x for c, x in zip(CLASSES, p)}}


def test_two_objects_two_tracks_and_a_person_taken_for_a_buoy_still_alerts():
    looks_like_buoy = (0.0, 0.3, 0.7, 0.0)  # a person the network calls a buoy
    boat = (0.95, 0.0, 0.0, 0.05)
    records = []
    for k in range(10):
        records.append(detection(k, 0.2 * k, 0.0, looks_like_buoy))  # drifting 1.8 m/s
        records.append(detection(k, 50.0, 30.0 + 0.1 * k, boat))
    tracks = track(records, CLASSES, PipelineConfig())
    assert len(tracks) == 2
    person, ship = sorted(tracks, key=lambda t: t["probabilities"]["boat"])
    assert person["detections"] == ship["detections"] == 10
    assert person["class"] == "buoy" and person["alert"] is not None and person["alert"]["frame"] == "f0"
    assert ship["class"] == "boat" and ship["alert"] is None
    # with the person's threshold as high as the other classes' no alert is raised
    strict = track(records, CLASSES, PipelineConfig(person_alert=0.5))
    assert all(t["alert"] is None for t in strict)


def test_a_jump_beyond_the_gate_starts_a_new_track():
    p = (0.0, 0.0, 0.0, 1.0)
    records = [detection(0, 0.0, 0.0, p), detection(1, 0.5, 0.0, p), detection(2, 30.0, 0.0, p)]
    assert [t["detections"] for t in track(records, CLASSES, PipelineConfig(gate_m=8.0))] == [2, 1]


def test_a_track_unseen_longer_than_the_gap_ends_and_its_mean_is_its_own():
    # a person seen on frames 0-3, gone 3 s (> max_gap_s 2), seen again on the same spot:
    # a second track, whose mean P(person) is of its own detections (0.1), not of both
    seen = (0.0, 0.9, 0.1, 0.0)
    faint = (0.0, 0.1, 0.9, 0.0)
    records = [detection(k, 0.0, 0.0, seen) for k in range(4)]
    records += [detection(k, 0.0, 0.0, faint) for k in range(31, 35)]
    first, second = track(records, CLASSES, PipelineConfig(max_gap_s=2.0))
    assert (first["detections"], second["detections"]) == (4, 4)
    assert first["alert"] is not None and second["alert"] is None
    assert abs(second["probabilities"]["person"] - 0.1) < 1e-12 and second["class"] == "buoy"
    # within the gap it is one track: mean P(person) (4 x 0.9 + 4 x 0.1) / 8 = 0.5
    (joined,) = track(records, CLASSES, PipelineConfig(max_gap_s=4.0))
    assert joined["detections"] == 8 and abs(joined["probabilities"]["person"] - 0.5) < 1e-12
