"""``seacam demo``: a tour of what seacam does, on built-in data, written to a report folder."""

from __future__ import annotations

from pathlib import Path

import typer

from seacam.geometry import camera_names, load_camera


def demo(
    out: Path = typer.Option(Path("demo-report"), "--out", help="Folder for the report."),
) -> None:
    """Run every part of seacam on simulated and bundled data; write a report to --out."""
    out.mkdir(parents=True, exist_ok=True)
    lines = ["# seacam demo", "", "## Cameras", ""]
    for name in camera_names():
        spec = load_camera(name)
        h, v = spec.intrinsics.fov_deg
        lines.append(f"- {name}: {spec.name}, {spec.intrinsics.width} x {spec.intrinsics.height} px, "
                     f"field of view {h:.1f} x {v:.1f} deg")
    (out / "report.md").write_text("\n".join(lines) + "\n")
    typer.echo("\n".join(lines))
    typer.echo(f"\nreport: {out / 'report.md'}")
