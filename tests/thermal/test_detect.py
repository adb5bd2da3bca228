"""The GMM detector on synthetic sequences: objects found, wave noise ignored, FFC jumps."""

import numpy as np

from seacam.thermal import Detector, DetectorConfig, normalisation_of, to_8bit


def found(blobs, box, margin=2):
    u0, v0, u1, v1 = box
    return any(u0 - margin <= b.centre_px[0] <= u1 + margin and v0 - margin <= b.centre_px[1] <= v1 + margin
               for b in blobs)


def run(frames, config=DetectorConfig()):
    norm = normalisation_of(iter(frames))
    detector = Detector(config)
    return [detector.detect(to_8bit(f, norm)) for f in frames]


def test_objects_found_and_no_false_ones(make_sequence):
    frames, boxes = make_sequence(30, seed=1)
    results = run(frames)
    for (blobs, _), frame_boxes in zip(results[1:], boxes[1:]):
        assert all(found(blobs, box) for box in frame_boxes)
        assert len(blobs) == len(frame_boxes)


def test_flat_field_jump_does_not_fill_the_frame_with_false_objects(make_sequence):
    frames, boxes = make_sequence(30, seed=2, jump_at=15)
    results = run(frames)
    restarts = [k for k, (_, restarted) in enumerate(results) if restarted]
    assert restarts == [0, 15]
    lost = sum(not all(found(b, box) for box in fb) for (b, _), fb in zip(results[1:], boxes[1:]))
    assert lost <= 2  # no more than a frame or two dropped around the jump
    assert max(len(b) for b, _ in results) <= len(boxes[0]) + 1
    # the jump is seen from the frame's global offset (the model restarts there) and
    # only there: the slow drift of 0.3 counts a frame is not a jump
    assert DetectorConfig().jump_levels < 60.0 * 255.0 / (norm_range(frames))


def norm_range(frames):
    n = normalisation_of(iter(frames))
    return n.high - n.low


def test_normalisation_is_dataset_wide_and_streaming(make_sequence):
    frames, _ = make_sequence(5, seed=3)
    norm = normalisation_of((f for f in frames), clip_fraction=0.0)
    assert norm.low == min(f.min() for f in frames) and norm.high == max(f.max() for f in frames)
    eight = to_8bit(frames[0], norm)
    assert eight.dtype == np.uint8 and eight.min() >= 0


def test_a_pallet_is_found_on_the_restart_frame_itself():
    # 50 grey levels over a sea of 3 levels' noise: a settled model's threshold is 2.5 x 15
    # levels, a fresh Gaussian's twice that; the restart must not search with the latter
    rng = np.random.default_rng(4)
    frame = np.clip(rng.normal(100.0, 3.0, (256, 320)), 0, 255)
    frame[120:126, 150:154] += 50.0
    blobs, restarted = Detector().detect(frame.round().astype(np.uint8))
    assert restarted
    assert found(blobs, (150, 120, 154, 126)) and len(blobs) == 1
