import pytest

from seacam.cli import main
from seacam.errors import BadInputError
from seacam.geometry import camera_names, load_camera, parse_camera


def test_the_thesis_cameras_are_built_in():
    names = camera_names()
    for name in ("lumix-gf6-45mm", "flir-cm3-kowa-8.5mm", "dji-fc350", "flir-tau2-19mm", "ir-640x480-7.5mm"):
        assert name in names
        spec = load_camera(name)
        assert spec.intrinsics.width > 0 and spec.name


def test_table_3_1_and_4_1_values():
    gf6 = load_camera("lumix-gf6-45mm")
    assert (gf6.intrinsics.width, gf6.intrinsics.height) == (4608, 3464)
    assert gf6.intrinsics.fx == pytest.approx(45.0 / 3.45e-3)
    cm3 = load_camera("flir-cm3-kowa-8.5mm")
    assert cm3.intrinsics.fx == pytest.approx(8.5 / 3.45e-3)


def test_calibrated_values_win(tmp_path):
    text = 'name="c"\nwidth_px=100\nheight_px=80\npixel_pitch_um=5\nfocal_length_mm=10\nfx_px=1234.5\nfy_px=1230\ncx_px=51\n'
    spec = parse_camera(text)
    assert spec.intrinsics.fx == 1234.5 and spec.intrinsics.cx == 51 and spec.intrinsics.cy == 39.5


def test_only_calibrated_intrinsics_is_complete():
    spec = parse_camera('name="c"\nwidth_px=100\nheight_px=80\nfx_px=500\nfy_px=500\nk1=-0.1\n')
    assert spec.distortion.k1 == -0.1


@pytest.mark.parametrize(
    "text, field",
    [
        ('width_px=100\nheight_px=80\npixel_pitch_um=5\nfocal_length_mm=10\n', "name"),
        ('name="c"\nwidth_px=100\nheight_px=80\npixel_pitch_um=5\n', "focal_length_mm"),
        ('name="c"\nwidth_px="wide"\nheight_px=80\npixel_pitch_um=5\nfocal_length_mm=10\n', "width_px"),
        ('name="c"\nwidth_px=100.5\nheight_px=80\npixel_pitch_um=5\nfocal_length_mm=10\n', "width_px"),
        ('name="c"\nwidth_px=100\nheight_px=80\npixel_pitch_um=-5\nfocal_length_mm=10\n', "pixel_pitch_um"),
        ('name="c"\nwidth_px=100\nheight_px=80\npixel_pitch_um=5\nfocal_length_mm=10\nk9=1\n', "k9"),
        ('name="c"\nwidth_px=100\nheight_px=80\nfx_px=500\n', "fy_px"),
        ('name="c"\nwidth_px=100\nheight_px=80\nhfov_deg=190\nvfov_deg=40\n', "hfov_deg"),
        ('name = \n', "camera file"),
    ],
)
def test_bad_camera_files_name_the_field(text, field, tmp_path):
    with pytest.raises(BadInputError, match=field):
        parse_camera(text, source="cam.toml")
    path = tmp_path / "cam.toml"
    path.write_text(text)
    assert main(["camera", "show", str(path)]) == 2


def test_cli_error_is_one_line(tmp_path, capsys):
    path = tmp_path / "cam.toml"
    path.write_text('name="c"\nwidth_px="wide"\nheight_px=80\npixel_pitch_um=5\nfocal_length_mm=10\n')
    assert main(["camera", "show", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "width_px" in err and str(path) in err


def test_unknown_camera_exits_2(capsys):
    assert main(["camera", "show", "no-such-camera"]) == 2
    assert "no-such-camera" in capsys.readouterr().err
