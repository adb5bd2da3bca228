"""`seacam demo` runs with no arguments and writes a report with its pictures."""

from seacam.cli import main


def test_demo_writes_a_report(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path)]) == 0
    page = (tmp_path / "report.html").read_text()
    assert "Camera geometry" in page and (tmp_path / "footprint_fc350.png").stat().st_size > 10_000
    assert (tmp_path / "holmenkollen_pole.jpg").is_file()
