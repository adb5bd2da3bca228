"""``seacam thermal detect|run --model-scale`` reaches the detector's config and ``train
--learning-rate`` is checked; bad values exit 2 in one line naming the option. (The
learning rate reaching a trained model: tests/thermal/test_thermal_cli.py.)"""

import pytest

from seacam.cli import main
from seacam.thermal import classifier, pipeline
from seacam.thermal.detect import DetectorConfig


@pytest.fixture
def captured(monkeypatch):
    """run_stream replaced by one that keeps the config it is given (no frame is processed)."""
    configs = []

    def fake_run_stream(frames, poses, spec, normalisation, config, out, model=None, force=False, progress=True,
                        settings=None):
        configs.append(config)
        return {"frames": 0, "frames_skipped": 0, "detections": 0}

    monkeypatch.setattr(pipeline, "run_stream", fake_run_stream)
    monkeypatch.setattr(classifier, "load_model", lambda folder: None)  # run's model folder is not read
    return configs


def _command(name, paths, poses, out, *extra):
    model = ["--model", str(out.parent)] if name == "run" else []
    return ["thermal", name, *map(str, paths), "--poses", str(poses), "--camera", "flir-tau2-19mm", *model,
            "--out", str(out), "--range-counts", "7000,9000", "--no-annotate", *extra]


@pytest.mark.parametrize("name", ["detect", "run"])
def test_model_scale_reaches_the_detector_config(name, captured, make_sequence, write_frames, tmp_path, capsys):
    frames, _ = make_sequence(2, seed=1)
    paths, poses = write_frames(tmp_path / "frames", frames)
    for k, extra in enumerate([["--model-scale", "1"], []]):
        assert main(_command(name, paths, poses, tmp_path / f"out{k}", *extra)) == 0
    assert [c.detector.model_scale for c in captured] == [1, DetectorConfig().model_scale] == [1, 2]
    for bad in ["0", "3"]:
        assert main(_command(name, paths, poses, tmp_path / "bad", "--model-scale", bad)) == 2
        err = capsys.readouterr().err
        assert "--model-scale" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert len(captured) == 2  # no bad value reached the pipeline


def test_bad_learning_rate_exits_2_naming_it(tmp_path, capsys):
    for bad in ["0", "nan", "inf"]:
        assert main(["thermal", "train", str(tmp_path / "no-dataset"), "--out", str(tmp_path / "m"),
                     "--learning-rate", bad]) == 2
        err = capsys.readouterr().err
        assert "--learning-rate" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
