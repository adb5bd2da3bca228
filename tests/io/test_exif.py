"""Poses from a drone photo's own tags: a JPEG written here with Pillow (EXIF GPS and date
IFDs) and a DJI-style XMP packet, read back."""

import json
import math
import struct
from datetime import datetime, timezone
from pathlib import Path

import pytest
from PIL import Image
from PIL.TiffImagePlugin import IFDRational

from seacam.cli.main import main
from seacam.errors import BadInputError
from seacam.io.exif import read_photo_pose, read_photo_poses

XMP_ATTRIBUTES = """<x:xmpmeta xmlns:x="adobe:ns:meta/">
 <rdf:RDF xmlns:rdf="http://www.w3.org/1999/02/22-rdf-syntax-ns#">
  <rdf:Description rdf:about="DJI Meta Data" xmlns:drone-dji="http://www.dji.com/drone-dji/1.0/"
    drone-dji:AbsoluteAltitude="+123.45" drone-dji:RelativeAltitude="+98.70"
    drone-dji:GimbalRollDegree="+0.50" drone-dji:GimbalPitchDegree="-35.20" drone-dji:GimbalYawDegree="-120.40"
    drone-dji:FlightYawDegree="-118.00"/>
 </rdf:RDF>
</x:xmpmeta>"""

# the same fields as child elements, as some writers put them
XMP_ELEMENTS = """<x:xmpmeta xmlns:x="adobe:ns:meta/"><rdf:RDF xmlns:rdf="http://www.w3.org/1999/02/22-rdf-syntax-ns#">
<rdf:Description xmlns:drone-dji="http://www.dji.com/drone-dji/1.0/">
<drone-dji:GimbalRollDegree>0.5</drone-dji:GimbalRollDegree><drone-dji:GimbalPitchDegree>-35.2</drone-dji:GimbalPitchDegree>
<drone-dji:GimbalYawDegree>-120.4</drone-dji:GimbalYawDegree></rdf:Description></rdf:RDF></x:xmpmeta>"""


def write_photo(path: Path, xmp: str | None = XMP_ATTRIBUTES, gps: bool = True, altitude_ref: bytes = b"\x00") -> Path:
    """A JPEG with GPS 63 deg 26' 12.5" S, 10 deg 24' 36" W, 55.5 m, taken 2024-05-17
    10:20:30.250 at UTC+2, and (optionally) an XMP packet in its own APP1 segment."""
    exif = Image.Exif()
    if gps:
        exif.get_ifd(0x8825).update({1: "S", 2: (IFDRational(63), IFDRational(26), IFDRational(1250, 100)), 3: "W",
                                     4: (IFDRational(10), IFDRational(24), IFDRational(36)), 5: altitude_ref,
                                     6: IFDRational(555, 10)})
    exif.get_ifd(0x8769).update({0x9003: "2024:05:17 10:20:30", 0x9291: "250", 0x9011: "+02:00"})
    Image.new("RGB", (64, 48), (90, 120, 200)).save(path, exif=exif)
    if xmp is not None:
        data = path.read_bytes()
        payload = b"http://ns.adobe.com/xap/1.0/\x00" + xmp.encode()
        path.write_bytes(data[:2] + b"\xff\xe1" + struct.pack(">H", len(payload) + 2) + payload + data[2:])
    return path


LAT = -(63 + 26 / 60 + 12.5 / 3600)
LON = -(10 + 24 / 60 + 36 / 3600)
TIME_S = datetime(2024, 5, 17, 8, 20, 30, 250000, tzinfo=timezone.utc).timestamp()


def test_a_dji_photo_gives_its_pose(tmp_path):
    pose = read_photo_pose(write_photo(tmp_path / "DJI_0001.JPG"))
    assert pose.name == "DJI_0001.JPG" and pose.frame == "camera"
    assert (pose.lat_deg, pose.lon_deg) == pytest.approx((LAT, LON), abs=1e-12)
    assert pose.alt_m == pytest.approx(123.45)  # AbsoluteAltitude wins over GPSAltitude
    assert pose.attitude_deg == pytest.approx((0.5, -35.2, -120.4))
    assert pose.time_s == pytest.approx(TIME_S, abs=1e-6)


def test_the_relative_height_adds_the_takeoff_height(tmp_path):
    pose = read_photo_pose(write_photo(tmp_path / "a.jpg"), height="relative", takeoff_alt_m=4.0)
    assert pose.alt_m == pytest.approx(102.7)


def test_xmp_fields_may_be_elements_and_gps_altitude_is_the_fallback(tmp_path):
    pose = read_photo_pose(write_photo(tmp_path / "a.jpg", xmp=XMP_ELEMENTS))
    assert pose.attitude_deg == pytest.approx((0.5, -35.2, -120.4)) and pose.alt_m == pytest.approx(55.5)


def test_gps_altitude_below_sea_level_is_refused(tmp_path):
    with pytest.raises(BadInputError) as caught:
        read_photo_pose(write_photo(tmp_path / "a.jpg", xmp=XMP_ELEMENTS, altitude_ref=b"\x01"))
    assert caught.value.field == "alt_m" and "-55.5" in caught.value.problem


@pytest.mark.parametrize("kwargs, needle", [({"gps": False}, "no GPS position"), ({"xmp": None}, "no gimbal attitude")])
def test_a_photo_without_its_tags_is_refused(tmp_path, kwargs, needle):
    with pytest.raises(BadInputError, match=needle):
        read_photo_pose(write_photo(tmp_path / "a.jpg", **kwargs))


def test_many_photos_make_a_table(tmp_path):
    table = read_photo_poses([write_photo(tmp_path / "a.jpg"), write_photo(tmp_path / "b.jpg")])
    assert [p.name for p in table.poses] == ["a.jpg", "b.jpg"]


def test_cli_locate_from_a_photo(tmp_path, capsys):
    """The principal point's ray has the camera's own heading and elevation: it meets the sea
    at azimuth 360 - 120.4 deg, 123.45 / tan(35.2 deg) m away (flat sea: the curvature moves it 2e-5)."""
    (tmp_path / "cam.toml").write_text('name = "p"\nwidth_px = 1280\nheight_px = 960\nfx_px = 1000.0\nfy_px = 1000.0\n'
                                       'cx_px = 640.0\ncy_px = 480.0\n')
    photo = write_photo(tmp_path / "a.jpg")
    code = main(["camera", "locate", "--camera", str(tmp_path / "cam.toml"), "--photo", str(photo),
                 "--pixel", "640,480", "--refraction", "0", "--json"])
    record = json.loads(capsys.readouterr().out)[0]
    assert code == 0 and record["azimuth_deg"] == pytest.approx(360 - 120.4, abs=1e-6)
    assert record["ground_distance_m"] == pytest.approx(123.45 / math.tan(math.radians(35.2)), rel=1e-4)


def test_a_photo_that_is_not_an_image_exits_2_with_one_line(tmp_path, capsys):
    (tmp_path / "x.jpg").write_bytes(b"\x00" * 100)
    code = main(["camera", "locate", "--camera", "dji-fc350", "--photo", str(tmp_path / "x.jpg"), "--pixel", "1,1"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "x.jpg" in err


def test_dji_xmp_position_is_the_fallback_with_djis_spelling(tmp_path):
    xmp = XMP_ATTRIBUTES.replace('drone-dji:FlightYawDegree="-118.00"',
                                 'drone-dji:GpsLatitude="63.1234" drone-dji:GpsLongtitude="-10.5"')
    pose = read_photo_pose(write_photo(tmp_path / "a.jpg", xmp=xmp, gps=False))
    assert (pose.lat_deg, pose.lon_deg) == (63.1234, -10.5)
