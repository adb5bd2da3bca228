"""`seacam demo` runs with no arguments and writes a report with its pictures."""

import re

from seacam.cli import main


def test_demo_writes_a_report_whose_pictures_exist(tmp_path, monkeypatch, capsys, real_data):
    real_data("dem", "N69E018.hgt")  # the demo reads both (through SEACAM_DATA)
    real_data("holmenkollen")
    monkeypatch.chdir(tmp_path)  # a relative --out, as `make demo` gives
    assert main(["demo", "--out", "report"]) == 0
    folder = tmp_path / "report"
    page = (folder / "report.html").read_text()
    assert "Camera geometry" in page and "Attitude from the skyline" in page and "Search planning" in page
    pictures = re.findall(r'src="([^"]+)"', page)
    assert len(pictures) >= 5
    for picture in pictures:
        assert (folder / picture).stat().st_size > 10_000, picture
    assert (folder / "holmenkollen_pole.jpg").is_file()
