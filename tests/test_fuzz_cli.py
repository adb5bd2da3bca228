"""Malformed invocations of every mounted command, run in-process through ``main(argv)``.

The commands are found by walking the click command tree, so a new command is covered as
soon as it is mounted. Every case must end with exit code 2 and exactly one line on stderr
that names the flag, file field or command at fault; never a traceback, never a hang
(each case runs under a time limit), never a NaN in a file it writes. Docs: docs/cli.md.
"""

from __future__ import annotations

import contextlib
import json
import math
import re
import signal
import typing
import warnings
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from seacam.cli.main import command_tree, main

CASE_LIMIT_S = 20.0
ROOT = command_tree()


def _walk(node, path=()):
    subs = getattr(node, "commands", None)
    if subs:
        yield path, node, True
        for name, sub in sorted(subs.items()):
            yield from _walk(sub, path + (name,))
    else:
        yield path, node, False


GROUPS = [path for path, _, group in _walk(ROOT) if group]
LEAVES = {path: node for path, node, group in _walk(ROOT) if not group}


def _number_type(param):
    """int or float for a numeric option (typer >= 0.29 keeps the annotation), else None."""
    descriptor = getattr(param, "type_descriptor", None)
    if descriptor is not None:
        kind = descriptor.annotation
        inner = [a for a in typing.get_args(kind) if a is not type(None)]
        kind = inner[0] if inner else kind
    else:  # click's own types
        kind = {"float": float, "integer": int}.get(getattr(getattr(param, "type", None), "name", ""), None)
    return kind if kind in (int, float) else None


def _flag(param) -> str:
    return param.opts[0] if param.opts else param.name


NUMERIC = [(path, _flag(p)) for path, node in LEAVES.items() for p in node.params
           if p.opts and not getattr(p, "hidden", False) and _number_type(p) is not None]
REQUIRED = {path: [p for p in node.params if p.required] for path, node in LEAVES.items()}



class Hang(Exception):
    pass


@contextlib.contextmanager
def time_limit(seconds: float):
    def stop(signum, frame):
        raise Hang(f"no answer within {seconds:g} s")

    previous = signal.signal(signal.SIGALRM, stop)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def run(capsys, argv):
    capsys.readouterr()
    with time_limit(CASE_LIMIT_S):
        code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def assert_refused(code, err, *names):
    """Exit 2, one line ``seacam: error: ...`` naming each of ``names``."""
    lines = err.strip().splitlines()
    assert "Traceback" not in err, err
    assert code == 2 and len(lines) == 1, (code, lines)
    assert lines[0].startswith("seacam: error: "), lines[0]
    for name in names:
        assert name in lines[0], (name, lines[0])


def assert_no_nan_in(folder: Path):
    for path in folder.rglob("*"):
        if path.is_file() and path.suffix in (".csv", ".json", ".geojson", ".plan", ".html"):
            assert not re.search(r"\bnan\b", path.read_text(), re.IGNORECASE), path


# ------------------------------------------------------------------ the tree itself
def test_the_walk_finds_every_mounted_command():
    names = {" ".join(path) for path in LEAVES}
    assert {"camera list", "camera show", "camera footprint", "camera locate", "camera project",
            "camera resect", "search area", "search pattern", "search simulate", "search compare",
            "attitude skyline-elements", "demo"} <= names
    assert len(LEAVES) >= 15 and len(NUMERIC) > 40


# ------------------------------------------------------------------ usage errors, every command
@pytest.mark.parametrize("path", GROUPS, ids=lambda p: " ".join(p) or "seacam")
def test_a_group_without_its_verb(capsys, path):
    code, out, err = run(capsys, list(path))
    assert_refused(code, err, "missing command")
    assert out == ""


@pytest.mark.parametrize("path", sorted(LEAVES), ids=" ".join)
def test_an_unknown_option(capsys, path):
    assert_refused(*run(capsys, [*path, "--no-such-option"])[::2], "--no-such-option")


@pytest.mark.parametrize("path", sorted(p for p in LEAVES if REQUIRED[p]), ids=" ".join)
def test_no_arguments_names_what_is_missing(capsys, path):
    code, _, err = run(capsys, list(path))
    names = [_flag(p) for p in REQUIRED[path]]
    assert_refused(code, err)
    assert any(name in err or name.upper() in err for name in names), err


@pytest.mark.parametrize("path, flag", NUMERIC, ids=lambda v: " ".join(v) if isinstance(v, tuple) else v)
def test_a_word_for_a_number(capsys, path, flag):
    assert_refused(*run(capsys, [*path, flag, "abc"])[::2], flag)


@pytest.mark.parametrize("value", ["nan", "inf", "-inf"])
@pytest.mark.parametrize("path, flag", NUMERIC, ids=lambda v: " ".join(v) if isinstance(v, tuple) else v)
def test_a_number_that_is_not_finite(capsys, path, flag, value):
    assert_refused(*run(capsys, [*path, flag, value])[::2], flag)


def test_an_unknown_command(capsys):
    assert_refused(*run(capsys, ["frobnicate"])[::2], "frobnicate")
    assert_refused(*run(capsys, ["camera", "frobnicate"])[::2], "frobnicate")


def test_help_and_version_are_not_errors(capsys):
    assert run(capsys, ["--version"])[0] == 0
    code, out, err = run(capsys, ["camera", "footprint", "--help"])
    assert code == 0 and "--altitude-m" in out and err == ""


# ------------------------------------------------------------------ interruption and warnings
def test_ctrl_c_exits_130_with_one_line(capsys, monkeypatch):
    import seacam.cli.camera as camera

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(camera, "footprint_report", interrupted)
    code, _, err = run(capsys, ["camera", "footprint", "--camera", "flir-tau2-19mm", "--altitude-m", "100"])
    assert code == 130 and err.strip().splitlines() == ["seacam: interrupted"]


def test_library_warnings_never_come_before_the_error_line(capsys, monkeypatch):
    import seacam.cli.camera as camera
    from seacam.errors import BadInputError

    def noisy(*args, **kwargs):
        warnings.warn("a library talks", UserWarning)
        raise BadInputError("--altitude-m", "refused on purpose")

    monkeypatch.setattr(camera, "footprint_report", noisy)
    code, _, err = run(capsys, ["camera", "footprint", "--camera", "flir-tau2-19mm", "--altitude-m", "100"])
    assert_refused(code, err, "--altitude-m")


def test_a_numeric_warning_in_seacam_code_is_an_error(capsys, monkeypatch):
    import numpy as np

    import seacam.cli.camera as camera

    scope = {"__name__": "seacam.geometry.fake", "np": np}
    exec("def overflow(*args, **kwargs):\n    return np.float64(1e308) * 10\n", scope)
    monkeypatch.setattr(camera, "footprint_report", scope["overflow"])
    code, _, err = run(capsys, ["camera", "footprint", "--camera", "flir-tau2-19mm", "--altitude-m", "100"])
    assert_refused(code, err, "overflow")


def test_warnings_after_a_success_follow_the_output(capsys, monkeypatch):
    import seacam.cli.camera as camera

    real = camera.footprint_report

    def chatty(*args, **kwargs):
        warnings.warn("heads up", UserWarning)
        return real(*args, **kwargs)

    monkeypatch.setattr(camera, "footprint_report", chatty)
    code, out, err = run(capsys, ["camera", "footprint", "--camera", "flir-tau2-19mm", "--altitude-m", "100"])
    assert code == 0 and "footprint" in out and err.strip() == "seacam: warning: UserWarning: heads up"


# ------------------------------------------------------------------ bad files and extremes
POSE = ["--camera", "dji-fc350", "--position", "63.4,10.4,65", "--camera-attitude-deg", "0,-20,45"]


@pytest.fixture
def files(tmp_path):
    latin1 = "u_px,v_px\n1,2\n# caf\xe9\n".encode("latin-1")
    paths = {
        "latin1_csv": tmp_path / "latin1.csv",
        "latin1_toml": tmp_path / "cam.toml",
        "bom_csv": tmp_path / "bom.csv",
        "folder": tmp_path / "folder",
        "a_file": tmp_path / "a_file",
        "poc_latin1": tmp_path / "poc_latin1.csv",
        "poc_bom": tmp_path / "poc_bom.csv",
    }
    paths["latin1_csv"].write_bytes(latin1)
    paths["latin1_toml"].write_bytes('name = "caf\xe9"\nwidth_px = 640\n'.encode("latin-1"))
    paths["bom_csv"].write_bytes("\ufeffu_px,v_px\n100,1500\n3000,100\n".encode("utf-8"))
    paths["folder"].mkdir()
    paths["a_file"].write_text("x")
    paths["poc_latin1"].write_bytes("1,2\n3,\xe9\n".encode("latin-1"))
    paths["poc_bom"].write_bytes("\ufeff1,2,1\n2,4,2\n1,2,1\n".encode("utf-8"))
    return paths


BAD = [
    # files that are not UTF-8
    (["camera", "show", "--camera", "{latin1_toml}"], ["--camera", "UTF-8"]),
    (["camera", "locate", *POSE, "--pixels", "{latin1_csv}"], ["--pixels", "UTF-8"]),
    (["camera", "project", *POSE, "--points", "{latin1_csv}"], ["--points", "UTF-8"]),
    (["camera", "resect", "--camera", "dji-fc350", "--position", "63.4,10.4,65", "--gcps", "{latin1_csv}"],
     ["--gcps", "UTF-8"]),
    (["search", "simulate", "--poc-map", "{poc_latin1}"], ["--poc-map", "UTF-8"]),
    # outputs that are folders, or below a file
    (["camera", "locate", *POSE, "--pixel", "1,2", "--out", "{folder}"], ["--out"]),
    (["camera", "locate", *POSE, "--pixel", "1,2", "--out", "{a_file}/x.csv"], ["--out", "a_file"]),
    (["camera", "footprint", "--camera", "dji-fc350", "--altitude-m", "50", "--plot", "{folder}"], ["--plot"]),
    (["search", "area", "--out", "{a_file}"], ["--out"]),
    (["search", "area", "--out", "{a_file}/sub"], ["--out"]),
    (["search", "pattern", "--kind", "sector", "--out", "{folder}"], ["--out"]),
    (["search", "pattern", "--kind", "sector", "--out", "{a_file}/p.plan"], ["--out"]),
    # extremes
    (["camera", "footprint", "--camera", "dji-fc350", "--altitude-m", "1e308"], ["--altitude-m"]),
    (["camera", "footprint", "--camera", "dji-fc350", "--altitude", "1e308"], ["--altitude-m"]),
    (["camera", "locate", "--camera", "dji-fc350", "--position", "63,10,1e308", "--camera-attitude-deg", "0,-20,0",
      "--pixel", "1,2"], ["--position altitude"]),
    (["camera", "footprint", "--camera", "dji-fc350", "--altitude-m", "100", "--pitch-deg", "90"],
     ["--pitch-deg", "sees no sea"]),
    (["camera", "locate", *POSE, "--pixel", "1,nan"], ["--pixel"]),
    (["camera", "project", *POSE, "--point", "63.4,1e9,0"], ["--point longitude"]),
    (["camera", "locate", "--camera", "dji-fc350", "--position", "63.4,10.4,65", "--body-attitude-deg", "0,0,0",
      "--lever-arm-m", "0,0,1e9", "--pixel", "1,2"], ["--lever-arm-m"]),
    (["camera", "locate", *POSE, "--refraction", "2", "--pixel", "1,2"], ["--refraction"]),
    (["search", "area", "--cell-m", "1e-3"], ["--cell-m", "TiB"]),
    (["search", "area", "--cell", "1e-3"], ["--cell-m"]),
    (["search", "area", "--facilities", "-1"], ["--facilities"]),
    (["search", "pattern", "--kind", "expanding-square", "--spacing-m", "1e-3", "--out", "{folder}/p.plan"],
     ["--spacing-m", "waypoints"]),
    (["search", "pattern", "--kind", "parallel", "--spacing", "1e-3", "--out", "{folder}/p.plan"], ["--spacing-m"]),
    (["search", "pattern", "--kind", "sector", "--side-m", "1e9", "--out", "{folder}/p.plan"], ["--side-m"]),
    (["search", "pattern", "--kind", "sector", "--first-course-deg", "nan", "--out", "{folder}/p.plan"],
     ["--first-course-deg"]),
    (["search", "simulate", "--duration-min", "inf"], ["--duration-min"]),
    (["search", "simulate", "--minutes", "inf"], ["--duration-min"]),
    (["search", "simulate", "--separation-m", "nan"], ["--separation-m"]),
    (["search", "simulate", "--seed", "-1"], ["--seed"]),
    (["search", "simulate", "--runs", "0"], ["--runs"]),
    (["search", "simulate", "--runs", "100000000"], ["--runs"]),
    (["search", "simulate", "--uavs", "0"], ["--uavs"]),
    (["search", "simulate", "--wind-from-deg", "nan"], ["--wind-from-deg"]),
    (["search", "simulate", "--wind", "nan@45"], ["--wind"]),
    (["search", "simulate", "--wind-speed-mps", "30"], ["--wind-speed-mps"]),
    (["search", "simulate", "--particles", "1"], ["--particles"]),
    (["search", "compare", "--uavs", "1", "--runs", "1", "--duration-min", "0.05", "--particles", "2",
      "--iterations", "0", "--pattern-airspeed-mps", "1e-9"], ["--pattern-airspeed-mps"]),
    (["search", "simulate", "--animate", "avi"], ["--animate"]),
    (["search", "simulate", "--poc-model", "flat"], ["--poc-model"]),
    (["search", "compare", "--uavs", "0,1"], ["--uavs"]),
    (["search", "compare", "--uavs", "1,99"], ["--uavs"]),
    (["search", "compare", "--spacing-m", "nan"], ["--spacing-m"]),
    (["attitude", "skyline-elements", "--dsm", "{a_file}", "--position", "69,18,100", "--out", "{folder}/e.csv",
      "--n-lines", "3000000"], ["--n-lines"]),
    (["attitude", "skyline-elements", "--dsm", "{a_file}", "--position", "69,18,1e308", "--out", "{folder}/e.csv"],
     ["--position altitude"]),
    (["attitude", "skyline-elements", "--dsm", "{a_file}", "--position", "69,18,100", "--out", "{folder}"],
     ["--out"]),
    (["attitude", "skyline-elements", "--dsm", "{a_file}", "--position", "69,18,100", "--out", "{folder}/e.csv",
      "--refraction", "nan"], ["--refraction"]),
    (["attitude", "skyline-elements", "--dsm", "{a_file}", "--position", "69,18,100", "--out", "{folder}/e.csv",
      "--dsm-surface", "cubic"], ["--dsm-surface"]),
]


@pytest.mark.parametrize("argv, names", BAD, ids=lambda v: " ".join(v)[:90] if isinstance(v, list) else None)
def test_bad_input(capsys, files, argv, names):
    argv = [a.format(**files) for a in argv]
    assert_refused(*run(capsys, argv)[::2], *names)
    assert_no_nan_in(files["folder"])


def test_a_csv_with_a_byte_order_mark_is_read(capsys, files, tmp_path):
    out = tmp_path / "where.csv"
    code, _, err = run(capsys, ["camera", "locate", *POSE, "--pixels", files["bom_csv"], "--out", out])
    assert code == 0, err
    # the second pixel is above the horizon: its numbers are empty cells, never 'nan'
    assert "nan" not in out.read_text().lower() and len(out.read_text().splitlines()) == 3
    code, out_text, err = run(capsys, ["search", "simulate", "--uavs", "1", "--duration-min", "0.2", "--poc-map",
                                       files["poc_bom"], "--particles", "8", "--iterations", "2", "--json"])
    assert code == 0, err
    assert json.loads(out_text.strip().splitlines()[-1])["grid"] == [3, 3]


def test_no_nan_in_written_results(capsys, tmp_path):
    out = tmp_path / "sim"
    code, _, err = run(capsys, ["search", "simulate", "--uavs", "1", "--duration-min", "0.2", "--speed-mps", "16",
                                "--search-endurance-min", "4", "--particles", "8", "--iterations", "2",
                                "--out", out])
    assert code == 0, err
    assert_no_nan_in(out)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["minutes_to_50pct"] is None  # not reached in 0.2 min: null, not NaN


# ------------------------------------------------------------------ generated option values
RANGED = [("camera", "footprint", "--pitch-deg"), ("camera", "footprint", "--roll-deg"),
          ("camera", "footprint", "--lat-deg"), ("search", "pattern", "--side-m"),
          ("search", "pattern", "--spacing-m"), ("search", "pattern", "--speed-mps"),
          ("attitude", "skyline-elements", "--n-lines"), ("attitude", "skyline-elements", "--max-distance-m")]
VALUES = st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr), st.integers().map(str),
                   st.text(alphabet="0123456789.eE+-naif,@ ", max_size=10))


@settings(max_examples=60, suppress_health_check=[HealthCheck.function_scoped_fixture], deadline=None)
@given(case=st.sampled_from(RANGED), value=VALUES)
def test_generated_values_end_in_one_line(capsys, case, value):
    """With a required option left out, any value gives exit 2 and one line: the value's
    own error (naming its flag) or, if the value is fine, the missing option."""
    *path, flag = case
    code, _, err = run(capsys, [*path, flag, value])
    assert_refused(code, err)
    try:
        number = float(value)
    except ValueError:
        number = None
    if number is not None and not math.isfinite(number):
        assert flag in err


@pytest.mark.parametrize("path", sorted(LEAVES), ids=" ".join)
def test_every_option_has_a_help_text(path):
    bare = [_flag(p) for p in LEAVES[path].params
            if not getattr(p, "hidden", False) and not (getattr(p, "help", None) or "").strip()]
    assert bare == []


def test_the_error_lines_in_docs_cli_md_are_what_seacam_prints(capsys):
    import shlex

    page = (Path(__file__).resolve().parents[1] / "docs" / "cli.md").read_text()
    block = page.split("## Errors and exit codes", 1)[1].split("```", 2)[1]
    lines = block.strip().splitlines()
    pairs = [(lines[k][2:], lines[k + 1]) for k in range(len(lines) - 1) if lines[k].startswith("$ seacam ")]
    assert len(pairs) == 3
    for command, expected in pairs:
        code, _, err = run(capsys, shlex.split(command)[1:])
        assert code == 2 and err.strip() == expected


def test_the_python_examples_in_docs_cli_md_run():
    import re

    page = (Path(__file__).resolve().parents[1] / "docs" / "cli.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", page, re.S)
    assert blocks
    for block in blocks:
        exec(compile(block, "docs/cli.md", "exec"), {})


# ------------------------------------------------------------------ the attitude batches
@pytest.fixture
def frames(tmp_path, files):
    """A good 640 x 480 image, a truncated JPEG, a PNG header claiming 100000 x 100000 px."""
    import struct
    import zlib

    import cv2
    import numpy as np

    sky_over_sea = np.full((480, 640), 160, np.uint8)
    sky_over_sea[240:] = 60
    good = tmp_path / "good.png"
    cv2.imwrite(str(good), sky_over_sea)
    ok, jpeg = cv2.imencode(".jpg", np.full((480, 640), 100, np.uint8))
    truncated = tmp_path / "truncated.jpg"
    truncated.write_bytes(jpeg.tobytes()[: len(jpeg) // 2])
    def chunk(kind: bytes, payload: bytes) -> bytes:
        return struct.pack(">I", len(payload)) + kind + payload + struct.pack(">I", zlib.crc32(kind + payload))

    bomb = tmp_path / "bomb.png"
    bomb.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 100_000, 100_000, 8, 0, 0, 0, 0))
                     + chunk(b"IDAT", zlib.compress(b"\x00" * 64)) + chunk(b"IEND", b""))
    return {**files, "good": good, "truncated": truncated, "bomb": bomb}


ESTIMATE = ["attitude", "estimate", "{good}", "--dsm", "{a_file}", "--camera", "ir-640x480-7.5mm"]
HORIZON = ["attitude", "horizon", "{good}"]
ATTITUDE_BAD = [
    ([*HORIZON, "--out", "{folder}/h.csv", "--threshold", "2"], ["--threshold"]),
    ([*HORIZON, "--out", "{folder}/h.csv", "--camera", "ir-640x480-7.5mm", "--altitude-m", "1e308"],
     ["--altitude-m"]),
    ([*HORIZON, "--out", "{folder}/h.csv", "--camera", "ir-640x480-7.5mm", "--altitude", "1e308"], ["--altitude-m"]),
    ([*HORIZON, "--out", "{folder}/h.csv", "--camera", "ir-640x480-7.5mm", "--position", "69,18,1e308"],
     ["--position altitude"]),
    ([*HORIZON, "--out", "{folder}/h.csv", "--camera", "ir-640x480-7.5mm", "--poses", "{latin1_csv}"],
     ["--poses", "UTF-8"]),
    ([*HORIZON, "--out", "{folder}/h.csv", "--workers", "0"], ["--workers"]),
    ([*HORIZON, "--out", "{folder}"], ["--out"]),
    ([*HORIZON, "--out", "{a_file}/h.csv"], ["--out"]),
    ([*HORIZON, "--out", "{folder}/h.csv", "--method", "magic"], ["--method"]),
    ([*ESTIMATE, "--position", "69,18,1e308", "--out", "{folder}/e.csv"], ["--position altitude"]),
    ([*ESTIMATE, "--position", "69,18,100", "--out", "{folder}/e.csv", "--n-lines", "3000000"], ["--n-lines"]),
    ([*ESTIMATE, "--position", "69,18,100", "--out", "{folder}/e.csv", "--init-pitch-deg", "1e9"],
     ["--init-pitch-deg"]),
    ([*ESTIMATE, "--poses", "{latin1_csv}", "--out", "{folder}/e.csv"], ["--poses", "UTF-8"]),
    ([*ESTIMATE, "--poses", "{bom_csv}", "--out", "{folder}/e.csv"], ["bom.csv", "missing column"]),
    ([*ESTIMATE, "--position", "69,18,100", "--camera-attitude-deg", "0,0,0", "--out", "{folder}/e.csv"],
     ["--camera-attitude-deg"]),
    ([*ESTIMATE, "--position", "69,18,100", "--out", "{folder}"], ["--out"]),
    ([*ESTIMATE, "--position", "69,18,100", "--out", "{folder}/e.csv", "--camera", "{latin1_toml}"],
     ["--camera", "UTF-8"]),
    (["attitude", "calibrate", "{good}", "{good}", "--dsm", "{a_file}", "--camera", "ir-640x480-7.5mm", "--position",
      "69,18,100", "--sweep", "{bom_csv}", "--out", "{folder}/c.toml", "--n-lines", "3000000"], ["--n-lines"]),
    (["attitude", "calibrate", "{good}", "{good}", "--dsm", "{a_file}", "--camera", "ir-640x480-7.5mm", "--position",
      "69,18,100", "--sweep", "{bom_csv}", "--out", "{folder}"], ["--out"]),
]


@pytest.mark.parametrize("argv, names", ATTITUDE_BAD, ids=lambda v: " ".join(v)[:90] if isinstance(v, list) else None)
def test_bad_attitude_input(capsys, frames, argv, names):
    argv = [a.format(**frames) for a in argv]
    assert_refused(*run(capsys, argv)[::2], *names)
    assert_no_nan_in(frames["folder"])


@pytest.mark.parametrize("image, problem", [("truncated", "truncated JPEG"), ("bomb", "claims")])
def test_a_bad_frame_is_skipped_with_its_reason(capsys, frames, image, problem):
    """A frame the batch cannot read is reported (one 'skipped' line) and the run ends with
    exit 2 and one error line; the good frame's rows are written."""
    out = frames["folder"] / "h.csv"
    code, _, err = run(capsys, ["attitude", "horizon", frames["good"], frames[image], "--out", out])
    lines = err.strip().splitlines()
    assert "Traceback" not in err and code == 2 and len(lines) <= 3, lines
    assert lines[-1].startswith("seacam: error: IMAGES: ") and problem in lines[-1]
    assert any(line.startswith("seacam: skipped") and problem in line for line in lines[:-1])
    assert_no_nan_in(frames["folder"])
