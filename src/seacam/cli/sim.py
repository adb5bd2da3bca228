"""``seacam sim skyline``: render a photo of a DSM from a pose, with its true skyline."""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path
from typing import Optional

import typer

from seacam.cli import options as opt
from seacam.errors import BadInputError
from seacam.io import atomic_write_bytes, atomic_write_text, check_writable, dumps_json

__all__ = ["register", "photo_sidecar"]


def photo_sidecar(photo, image_name: str, scene, sensor, dsm_path: str) -> dict:
    """The JSON ground truth written beside a rendered photo."""
    camera = photo.camera
    yaw, pitch, roll = camera.attitude_deg
    k = camera.intrinsics
    d = camera.distortion
    lat, lon, _ = camera.frame.ned_to_geodetic(camera.position_ned)
    return {
        "image": image_name,
        "dsm": dsm_path,
        "camera": {"name": camera.spec.name, "source": camera.spec.source, "fx_px": k.fx, "fy_px": k.fy,
                   "cx_px": k.cx, "cy_px": k.cy, "skew": k.skew, "width_px": k.width, "height_px": k.height,
                   "k1": d.k1, "k2": d.k2, "p1": d.p1, "p2": d.p2, "k3": d.k3},
        "lat_deg": float(lat), "lon_deg": float(lon), "alt_m": camera.altitude_m,
        "yaw_deg": yaw, "pitch_deg": pitch, "roll_deg": roll,
        "refraction": camera.refraction,
        "scene": asdict(scene),
        "sensor": {"noise_std": sensor.noise_std, "blur_sigma_px": sensor.blur_sigma_px,
                   "bit_depth": sensor.bit_depth},
        "render_seconds": photo.seconds,
        "skyline_rows": photo.skyline_rows,  # NaN (outside the image) -> null
    }


app = typer.Typer(help="Render test photos with exact ground truth.", no_args_is_help=True)


def register(app: typer.Typer) -> None:
    @app.command("skyline")
    def skyline_command(
        dsm: Path = opt.dsm_option(),
        camera: str = opt.camera_option(),
        position: str = opt.position_option(),
        camera_attitude_deg: Optional[str] = opt.camera_attitude_option(),
        attitude_deg: Optional[str] = opt.legacy_attitude_option(),
        out: Path = opt.out_option("PNG to write (a JSON sidecar goes beside it).", required=True),
        noise_std: float = opt.number_option(2.0, "--noise-std", "Read noise, grey levels of 255.", 0.0, 255.0),
        blur_sigma_px: float = opt.number_option(0.8, "--blur-sigma-px", "Gaussian blur (optics), px.", 0.0, 50.0),
        haze_per_km: float = opt.number_option(0.03, "--haze-per-km", "Haze extinction, 1/km.", 0.0, 100.0),
        k1: float = opt.number_option(0.0, "--k1", "Radial lens distortion k1 applied in rendering.", -1.0, 1.0),
        refraction: float = opt.refraction_option(),
        dsm_surface: str = opt.dsm_surface_option(),
        seed: int = opt.seed_option(0),
        force: bool = opt.force_option(),
        json_out: bool = opt.json_option(),
    ) -> None:
        """Render a skyline photo of a DSM (terrain, sky, sea, haze) with its ground truth."""
        import cv2
        import numpy as np

        from seacam.terrain import read_dsm
        from seacam.geometry import Distortion, camera_attitude
        from seacam.geometry.camera import Camera
        from seacam.sim.sensor import SensorModel
        from seacam.sim.skyline import SkylineRenderer, SkylineScene

        lat, lon, alt = opt.parse_position(position)
        roll, pitch, yaw = opt.pick_camera_attitude(camera_attitude_deg, attitude_deg)
        if out.suffix.lower() != ".png":
            raise BadInputError("--out", f"must be a .png file, got {str(out)!r}")
        sidecar_path = out.with_suffix(".json")
        check_writable(out, force)
        check_writable(sidecar_path, force, "--out (sidecar)")
        spec = opt.load_camera_option(camera)
        scene = SkylineScene(haze_per_km=haze_per_km)
        sensor = SensorModel(noise_std=noise_std, blur_sigma_px=blur_sigma_px,
                             distortion=Distortion(k1=k1) if k1 else None)
        grid = read_dsm(dsm, surface=dsm_surface)
        pose = Camera.from_pose(spec, lat, lon, alt, camera_attitude(yaw, pitch, roll), refraction)
        photo = SkylineRenderer(grid, scene).render(pose, sensor, np.random.default_rng(seed))
        ok, encoded = cv2.imencode(".png", photo.image)
        if not ok:
            raise BadInputError("--out", f"could not encode {str(out)!r} as PNG")
        atomic_write_bytes(out, encoded.tobytes())
        sidecar = photo_sidecar(photo, out.name, scene, sensor, str(dsm))
        atomic_write_text(sidecar_path, dumps_json(sidecar))
        visible = np.isfinite(photo.skyline_rows)
        summary = {"out": str(out), "sidecar": str(sidecar_path), "width_px": spec.intrinsics.width,
                   "height_px": spec.intrinsics.height, "yaw_deg": yaw, "pitch_deg": pitch, "roll_deg": roll,
                   "skyline_columns": int(visible.sum()),
                   "skyline_row_min": float(np.nanmin(photo.skyline_rows)) if visible.any() else None,
                   "skyline_row_max": float(np.nanmax(photo.skyline_rows)) if visible.any() else None,
                   "sea_horizon_fraction": float(photo.elements.is_sea_horizon.mean()),
                   "render_seconds": photo.seconds}
        if json_out:
            typer.echo(dumps_json(summary))
        else:
            typer.echo(f"{out} ({spec.intrinsics.width} x {spec.intrinsics.height}); skyline in "
                       f"{summary['skyline_columns']} columns; truth in {sidecar_path}; "
                       f"{photo.seconds:.2f} s")


def register_sea(app: typer.Typer) -> None:
    @app.command("scenes")
    def scenes_command(json_out: bool = opt.json_option()) -> None:
        """List the built-in sea scenes (the thesis set-ups)."""
        from seacam.sim.scene_file import load_scene, scene_names

        rows = []
        for name in scene_names():
            try:
                scene = load_scene(name)
            except BadInputError as error:  # e.g. a coast whose DSM is in a data folder not here
                rows.append({"name": name, "unavailable": f"{error.field}: {error.problem}"})
                continue
            k = scene.camera.intrinsics
            rows.append({"name": name, "kind": scene.kind, "frames": scene.frames, "camera": scene.camera.name,
                         "size_px": [k.width, k.height], "description": scene.description})
        if json_out:
            typer.echo(dumps_json(rows))
            return
        for row in rows:
            if "unavailable" in row:
                typer.echo(f"{row['name']:<16} unavailable here: {row['unavailable']}")
            else:
                typer.echo(f"{row['name']:<16} {row['kind']:<8} {row['frames']:>5} frames  {row['description']}")

    @app.command("render")
    def render_command(
        scene: str = typer.Argument(..., help="A built-in scene name (seacam sim scenes) or a scene TOML file."),
        out: Path = opt.out_dir_option("Folder for the frames, their truth (JSON each, truth.csv), coco.json.",
                                       required=True),
        frames: Optional[int] = opt.number_option(None, "--frames", "Render only the first N frames (the scene's "
                                                  "short form).", 1, 10**7),
        seed: Optional[int] = opt.number_option(None, "--seed", "Seed of every random draw (default: the scene's); "
                                                "the same seed gives the same bytes.", 0, 2**63 - 1),
        force: bool = opt.force_option(),
        video: Optional[Path] = typer.Option(None, "--video", help="Also write an MP4 of the frames (8 bit; thermal "
                                             "mapped by the first frame's 0.5-99.5 % grey levels).",
                                             metavar="FILE.mp4", dir_okay=False),
        json_out: bool = opt.json_option(),
    ) -> None:
        """Render a sea scene (visible or thermal by its camera) with exact truth; resumes a stopped render."""
        from seacam.sim.scene_file import load_scene
        from seacam.sim.sequence import TRUTH_TABLE, render_sequence, write_video

        if video is not None:
            if video.suffix.lower() != ".mp4":
                raise BadInputError("--video", f"must be an .mp4 file, got {str(video)!r}")
            check_writable(video, force, "--video")
        loaded = load_scene(scene)
        total = loaded.frames if frames is None else min(frames, loaded.frames)
        result = render_sequence(loaded, out, total, seed, force)
        if video is not None:
            write_video(out, total, video, loaded.frame_rate_hz)
        summary = {"scene": loaded.name, "kind": loaded.kind, "out": str(out), "frames": total,
                   "rendered": len(result.new), "skipped": result.resumed,
                   "seed": loaded.seed if seed is None else seed, "truth_table": str(out / TRUTH_TABLE),
                   "video": str(video) if video else None}
        if json_out:
            typer.echo(dumps_json(summary))
        else:
            typer.echo(f"{out}: {total} {loaded.kind} frames of {loaded.name} ({len(result.new)} rendered, "
                       f"{result.resumed} already there); truth beside each, {TRUTH_TABLE}, coco.json")


register(app)
register_sea(app)
