"""``seacam demo``: every part of seacam on simulated (and, where present, bundled real)
data, with no arguments; writes a report a person can open (report.html)."""

from __future__ import annotations

import html
import time
from dataclasses import dataclass, field
from pathlib import Path

import typer

from seacam.attitude.demo import demo_attitude
from seacam.io.data import data_dir
from seacam.io import atomic_write_text, dumps_json
from seacam.search import demo_mission
from seacam.geometry import Camera, camera_attitude, load_camera
from seacam.geometry.footprint import footprint_report



@dataclass
class Section:
    """One part's results: a title, lines of text, pictures (paths relative to the report)."""

    title: str
    lines: list[str] = field(default_factory=list)
    pictures: list[str] = field(default_factory=list)
    figures: dict = field(default_factory=dict)


def geometry_section(out: Path) -> Section:
    from seacam.geometry.plots import annotate_photo, plot_footprint

    section = Section("Camera geometry")
    tau2 = load_camera("flir-tau2-19mm")
    report = footprint_report(tau2, 240.0, -90.0, 0.0, 63.0)
    section.lines.append(
        f"FLIR Tau2 19 mm at 240 m, nadir: a pixel covers {report['centre_pixel_across_m'] * 100:.1f} cm; "
        + ", ".join(f"{t['name']} {t['largest_px']:.1f} x {t['smallest_px']:.1f} px" for t in report["targets_at_centre"].values())
    )
    fc350 = load_camera("dji-fc350")
    slant = Camera.from_pose(fc350, 63.44, 10.34, 65.0, camera_attitude(0.0, -50.0, 0.0))
    section.pictures.append(plot_footprint(slant, out / "footprint_fc350.png").name)
    section.lines.append("DJI FC350 at 65 m, pitch -50 deg: its footprint on the sea (footprint_fc350.png).")
    section.figures["tau2_pixel_at_240m_m"] = report["centre_pixel_across_m"]
    photos = sorted((data_dir() / "holmenkollen").glob("*.txt"))
    if photos:
        import cv2

        from seacam.geometry.navfile import read_tek5030_camera

        nav = photos[len(photos) // 2]
        camera = read_tek5030_camera(nav, 1404, 936)
        pixel = camera.project_geodetic([59.963516], [10.667307], [321.0])
        image = cv2.imread(str(nav.with_suffix(".jpg")))
        section.pictures.append(annotate_photo(image, pixel, ["surveyed light pole"], out / "holmenkollen_pole.jpg").name)
        section.lines.append(
            f"Real photo {nav.stem} (Holmenkollen, tek5030 data): the surveyed light pole projected through the "
            f"helicopter's navigation data lands at pixel ({pixel[0, 0]:.0f}, {pixel[0, 1]:.0f})."
        )
    return section


def _part_section(function, title: str, out: Path) -> Section:
    folder = out / title.lower().replace(" ", "_")
    folder.mkdir(parents=True, exist_ok=True)
    result = function(folder)
    section = Section(title)
    for key, value in _flatten(result):
        if isinstance(value, (str, Path)):
            # a file the part wrote, named relative to the working directory or absolute:
            # the report names it relative to itself
            path = Path(value).resolve()
            relative = path.relative_to(out.resolve()) if path.is_relative_to(out.resolve()) else Path(value)
            if path.suffix.lower() in (".png", ".jpg", ".gif"):
                section.pictures.append(str(relative))
            else:
                section.lines.append(f"{key}: {relative}")
        else:
            section.figures[key] = value
            section.lines.append(f"{key}: {value:.6g}" if isinstance(value, float) else f"{key}: {value}")
    return section


def _flatten(mapping: dict, prefix: str = ""):
    """(dotted key, value) pairs of a nested dict."""
    for key, value in mapping.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            yield from _flatten(value, name + ".")
        else:
            yield name, value


def write_report(sections: list[Section], out: Path) -> Path:
    body = ["<h1>seacam demo</h1>"]
    markdown = ["# seacam demo", ""]
    for section in sections:
        body.append(f"<h2>{html.escape(section.title)}</h2><ul>")
        markdown += [f"## {section.title}", ""]
        for line in section.lines:
            body.append(f"<li>{html.escape(line)}</li>")
            markdown.append(f"- {line}")
        body.append("</ul>")
        for picture in section.pictures:
            body.append(f'<p><img src="{html.escape(picture)}" style="max-width:100%"></p>')
            markdown.append(f"![{picture}]({picture})")
        markdown.append("")
    page = "<!doctype html><meta charset='utf-8'><title>seacam demo</title><body style='font-family:sans-serif;max-width:60em'>"
    atomic_write_text(out / "report.html", page + "\n".join(body) + "</body>")
    atomic_write_text(out / "report.md", "\n".join(markdown) + "\n")
    return out / "report.html"


def demo(
    out: Path = typer.Option(Path("demo-report"), "--out", help="Folder for the report."),
    json_out: bool = typer.Option(False, "--json", help="Headline figures as JSON on stdout."),
) -> None:
    """Run every part of seacam on simulated and bundled data; write a report to --out."""
    out.mkdir(parents=True, exist_ok=True)
    sections = []
    parts = [
        (None, "Camera geometry"),
        (demo_attitude, "Attitude from the skyline"),
        (demo_mission, "Search planning"),
    ]
    for function, title in parts:
        start = time.perf_counter()
        typer.echo(f"[{title}] ...", err=True)
        section = geometry_section(out) if function is None else _part_section(function, title, out)
        section.lines.append(f"({time.perf_counter() - start:.1f} s)")
        sections.append(section)
    page = write_report(sections, out)
    if json_out:
        typer.echo(dumps_json({s.title: s.figures for s in sections}))
        return
    for section in sections:
        typer.echo(f"\n## {section.title}")
        for line in section.lines:
            typer.echo(f"  {line}")
        for picture in section.pictures:
            typer.echo(f"  picture: {out / picture}")
    typer.echo(f"\nreport: {page}")


