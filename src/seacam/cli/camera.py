"""``seacam camera``: look at a camera, where its pixels fall on the sea, where points
fall in its image, and its attitude from ground control points."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Optional

import numpy as np
import typer

from seacam.cli import options as opt
from seacam.cli.options import parse_numbers
from seacam.io import atomic_write_text, check_writable, csv_text, dumps_json
from seacam.errors import BadInputError
from seacam.geometry.camera import Camera
from seacam.geometry.footprint import footprint_report
from seacam.geometry.cameras import CameraSpec, camera_names
from seacam.geometry.orientation import camera_attitude
from seacam.geometry.resection import FITTABLE, resect

app = typer.Typer(help="Camera geometry: fields of view, footprints, pixels <-> positions.",
                  no_args_is_help=True)

_CAMERA_ARGUMENT = typer.Argument(None, hidden=True, metavar="CAMERA",
                                  help="Old form of --camera (the camera as a positional).")


def _camera_spec(camera: Optional[str], positional: Optional[str]) -> CameraSpec:
    """The --camera value, or the hidden old positional form (not both)."""
    return opt.load_camera_option(opt.alias(camera, positional, "--camera", "CAMERA (positional)",
                                            required=True))


@app.command("list")
def list_command(json_out: bool = opt.json_option()) -> None:
    """The built-in cameras: name, image size and field of view."""
    rows = []
    for name in camera_names():
        spec = opt.load_camera_option(name)
        hfov, vfov = spec.intrinsics.fov_deg
        rows.append({"name": name, "width_px": spec.intrinsics.width, "height_px": spec.intrinsics.height,
                     "hfov_deg": hfov, "vfov_deg": vfov})
    if json_out:
        typer.echo(dumps_json(rows))
        return
    for row in rows:
        typer.echo(f"{row['name']:<24} {row['width_px']:>5} x {row['height_px']:<5} px  "
                   f"{row['hfov_deg']:6.2f} x {row['vfov_deg']:6.2f} deg")


@app.command("show")
def show(camera: Optional[str] = opt.camera_option(required=False),
         camera_positional: Optional[str] = _CAMERA_ARGUMENT,
         json_out: bool = opt.json_option()) -> None:
    """Intrinsics, distortion and fields of view of a camera."""
    spec = _camera_spec(camera, camera_positional)
    k = spec.intrinsics
    hfov, vfov = k.fov_deg
    info = {
        "name": spec.name, "source": spec.source, "width_px": k.width, "height_px": k.height,
        "fx_px": k.fx, "fy_px": k.fy, "cx_px": k.cx, "cy_px": k.cy, "skew": k.skew,
        "k1": spec.distortion.k1, "k2": spec.distortion.k2, "p1": spec.distortion.p1,
        "p2": spec.distortion.p2, "k3": spec.distortion.k3,
        "hfov_deg": hfov, "vfov_deg": vfov, "pixel_angle_deg": math.degrees(k.pixel_angle_rad()),
        "focal_length_mm": spec.focal_length_mm, "pixel_pitch_um": spec.pixel_pitch_um,
    }
    if json_out:
        typer.echo(dumps_json(info))
        return
    typer.echo(f"{spec.name}  ({spec.source})")
    typer.echo(f"  image          {k.width} x {k.height} px")
    typer.echo(f"  focal length   fx {k.fx:.2f} px, fy {k.fy:.2f} px, skew {k.skew:g}")
    typer.echo(f"  principal pt   ({k.cx:.2f}, {k.cy:.2f}) px")
    typer.echo(f"  field of view  {hfov:.2f} x {vfov:.2f} deg")
    typer.echo(f"  pixel angle    {math.degrees(k.pixel_angle_rad()) * 3600:.2f} arcsec (eq. 3.8)")
    d = spec.distortion
    typer.echo(f"  distortion     k1 {d.k1:g}, k2 {d.k2:g}, p1 {d.p1:g}, p2 {d.p2:g}, k3 {d.k3:g}")


@app.command("footprint")
@opt.old_spellings({"--altitude": "--altitude-m"})
def footprint(
    camera: Optional[str] = opt.camera_option(required=False),
    camera_positional: Optional[str] = _CAMERA_ARGUMENT,
    altitude_m: float = opt.number_option(..., "--altitude-m", "Camera altitude, metres above mean sea level.",
                                          0.0, opt.MAX_ALTITUDE_M, open_low=True),
    pitch_deg: float = opt.number_option(-90.0, "--pitch-deg", "Optical axis elevation, degrees (nadir -90).",
                                         -90.0, 90.0),
    roll_deg: float = opt.number_option(0.0, "--roll-deg", "Roll about the optical axis, degrees.",
                                        -180.0, 180.0),
    lat_deg: float = opt.number_option(60.0, "--lat-deg", "Latitude, degrees (sets the earth's local radius).",
                                       -90.0, 90.0),
    plot: Optional[Path] = opt.plot_option("Also draw a map of the footprint (PNG; .png is added if missing)."),
    force: bool = opt.force_option(),
    json_out: bool = opt.json_option(),
) -> None:
    """Ground resolution, footprint on the sea, and pixels on a buoy, head, pallet and boat."""
    spec = _camera_spec(camera, camera_positional)
    plot = opt.plot_path(plot)
    if plot is not None:
        check_writable(plot, force, "--plot")
    report = footprint_report(spec, altitude_m, pitch_deg, roll_deg, lat_deg)
    if not report["image_centre_on_sea"] and not report["horizon_in_image"]:
        raise BadInputError("--pitch-deg", f"at pitch {pitch_deg:g} deg and roll {roll_deg:g} deg the whole "
                            "image is above the horizon: the camera sees no sea")
    _check_finite(report, ("footprint_area_km2", "footprint_farthest_m"), "--altitude-m")
    if plot is not None:
        from seacam.geometry.plots import plot_footprint

        posed = Camera.from_pose(spec, lat_deg, 0.0, altitude_m, camera_attitude(0.0, pitch_deg, roll_deg))
        plot_footprint(posed, plot)
        report["plot"] = str(plot)
    if json_out:
        typer.echo(dumps_json(report))
        return
    typer.echo(f"{spec.name} at {altitude_m:g} m, pitch {pitch_deg:g} deg, roll {roll_deg:g} deg")
    typer.echo(f"  footprint       {report['footprint_area_km2']:.4f} km^2, "
               f"{report['footprint_nearest_m']:.1f}-{report['footprint_farthest_m']:.1f} m from the foot")
    edges = [f"{name} " + (f"{width:.1f} m wide" if math.isfinite(width) else "above the horizon")
             for name, width in (("bottom", report["bottom_edge_width_m"]), ("top", report["top_edge_width_m"]))]
    typer.echo(f"  image edges     {', '.join(edges)}")
    if not report["image_centre_on_sea"]:
        typer.echo("  image centre    above the horizon: no ground resolution there")
        return
    typer.echo(f"  image centre    {report['centre_ground_distance_m']:.1f} m away (slant "
               f"{report['centre_slant_distance_m']:.1f} m), {report['centre_camera_to_object_angle_deg']:.2f} deg from nadir")
    typer.echo(f"  pixel there     {report['centre_pixel_across_m'] * 100:.2f} x {report['centre_pixel_along_m'] * 100:.2f} cm")
    for target in report["targets_at_centre"].values():
        typer.echo(f"  {target['name']:<26} {target['largest_px']:.2f} x {target['smallest_px']:.2f} px")


def _pixel_rows(pixel: list[str], pixels: Optional[Path]) -> np.ndarray:
    rows = [parse_numbers("--pixel", text, 2) for text in pixel]
    if pixels is not None:
        rows += [(r["u_px"], r["v_px"]) for r in opt.read_table(pixels, "--pixels", ["u_px", "v_px"])]
    if not rows:
        raise BadInputError("--pixel/--pixels", "give at least one pixel")
    return np.array(rows, dtype=float)


@app.command("locate")
@opt.pose_options
def locate(
    camera: str = opt.camera_option(),
    pose: opt.PoseOptions = None,
    pixel: list[str] = typer.Option([], "--pixel", metavar="U,V",
                                    help="A pixel U,V (column, row; 0,0 is the centre of the top-left pixel); repeatable."),
    pixels: Optional[Path] = typer.Option(None, "--pixels", metavar="FILE.csv", help="CSV with u_px, v_px columns."),
    refraction: float = opt.refraction_option(),
    out: Optional[Path] = opt.out_option("Write the results as CSV (one file)."),
    force: bool = opt.force_option(),
    json_out: bool = opt.json_option(),
) -> None:
    """Pixel -> latitude/longitude on the sea, distance and camera-to-object angle."""
    cam = opt.posed_camera(opt.load_camera_option(camera), pose, refraction)
    uv = _pixel_rows(pixel, pixels)
    if out is not None:
        check_writable(out, force)
    where = cam.locate(uv)
    on_sea = np.isfinite(where.ground_distance_m)
    records = []
    for i, (u, v) in enumerate(uv):
        records.append({
            "u_px": u, "v_px": v,
            "status": "ok" if on_sea[i] else "above horizon",
            "lat_deg": where.lat_deg[i], "lon_deg": where.lon_deg[i],
            "ground_distance_m": where.ground_distance_m[i],
            "slant_distance_m": where.slant_distance_m[i],
            "azimuth_deg": where.azimuth_deg[i],
            "camera_to_object_angle_deg": where.camera_to_object_angle_deg[i],
        })
    _emit(records, out, json_out)


@app.command("project")
@opt.pose_options
def project(
    camera: str = opt.camera_option(),
    pose: opt.PoseOptions = None,
    point: list[str] = typer.Option([], "--point", metavar="LAT,LON,ALT",
                                    help="A point: degrees, degrees, metres above mean sea level; repeatable."),
    points: Optional[Path] = typer.Option(None, "--points", metavar="FILE.csv",
                                          help="CSV with lat_deg, lon_deg, alt_m (metres above mean sea level)."),
    refraction: float = opt.refraction_option(),
    out: Optional[Path] = opt.out_option("Write the results as CSV (one file)."),
    force: bool = opt.force_option(),
    json_out: bool = opt.json_option(),
) -> None:
    """Latitude/longitude/altitude -> pixel, or 'behind camera' / 'outside image'."""
    cam = opt.posed_camera(opt.load_camera_option(camera), pose, refraction)
    rows = [parse_numbers("--point", text, 3) for text in point]
    if points is not None:
        rows += [(r["lat_deg"], r["lon_deg"], r["alt_m"])
                 for r in opt.read_table(points, "--points", ["lat_deg", "lon_deg", "alt_m"])]
    if not rows:
        raise BadInputError("--point/--points", "give at least one point")
    lla = np.array(rows, dtype=float)
    for lat, lon, alt in lla:
        opt.check_number("--point latitude (lat_deg)", lat, -90.0, 90.0)
        opt.check_number("--point longitude (lon_deg)", lon, -180.0, 360.0)
        opt.check_number("--point altitude (alt_m)", alt, -opt.MAX_ALTITUDE_M, opt.MAX_ALTITUDE_M)
    if out is not None:
        check_writable(out, force)
    uv = cam.project_geodetic(lla[:, 0], lla[:, 1], lla[:, 2])
    inside = cam.intrinsics.contains(uv)
    records = []
    for i, (lat, lon, alt) in enumerate(lla):
        behind = not np.isfinite(uv[i]).all()
        status = "behind camera" if behind else ("ok" if inside[i] else "outside image")
        records.append({"lat_deg": lat, "lon_deg": lon, "alt_m": alt, "status": status,
                        "u_px": uv[i, 0], "v_px": uv[i, 1]})
    _emit(records, out, json_out)


def _check_finite(report: dict, keys, flag: str) -> None:
    """Refuse a result whose ``keys`` are not finite (an input beyond what the maths carries)."""
    for key in keys:
        if not np.all(np.isfinite(np.asarray(report[key], dtype=float))):
            raise BadInputError(flag, f"gives a non-finite {key}: the input is outside the range this computation holds")


def _emit(records: list[dict], out: Optional[Path], json_out: bool) -> None:
    if out is not None:
        header = list(records[0])
        atomic_write_text(out, csv_text(header, ([r[h] for h in header] for r in records)))
    if json_out:
        typer.echo(dumps_json(records))
        return
    if out is None:
        header = list(records[0])
        widths = [max(len(h), 13) for h in header]
        typer.echo("  ".join(f"{h:>{w}}" for h, w in zip(header, widths)))
        for r in records:
            typer.echo("  ".join(_cell(h, r[h], w) for h, w in zip(header, widths)))
    else:
        typer.echo(f"wrote {len(records)} rows to {out}")


def _cell(key: str, value, width: int) -> str:
    if isinstance(value, str):
        return f"{value:>{width}}"
    if not math.isfinite(value):
        return f"{'-':>{width}}"
    decimals = 7 if key in ("lat_deg", "lon_deg") else (3 if key.endswith("_deg") else 2)
    return f"{value:>{width}.{decimals}f}"


@app.command("resect")
def resect_command(
    camera: str = opt.camera_option(),
    position: str = opt.position_option(),
    gcps: Path = typer.Option(..., "--gcps", metavar="FILE.csv",
                              help="Ground control points, CSV: lat_deg, lon_deg, alt_m (above mean sea level), u_px, v_px."),
    fit: str = typer.Option("", "--fit", metavar="NAMES", help=f"Also fit, comma-separated: {', '.join(FITTABLE)}."),
    refraction: float = opt.refraction_option(),
    json_out: bool = opt.json_option(),
) -> None:
    """Camera attitude (and optionally focal length, k1) from ground control points."""
    spec = opt.load_camera_option(camera)
    lat, lon, alt = opt.parse_position(position)
    names = tuple(name.strip() for name in fit.split(",") if name.strip())
    for name in names:
        if name not in FITTABLE:
            raise BadInputError("--fit", f"unknown parameter {name!r} (choose from {', '.join(FITTABLE)})")
    rows = opt.read_table(gcps, "--gcps", ["lat_deg", "lon_deg", "alt_m", "u_px", "v_px"])
    if len(rows) < 3:
        raise BadInputError("--gcps", f"need at least 3 ground control points, got {len(rows)}", str(gcps))
    cam = Camera.from_pose(spec, lat, lon, alt, camera_attitude(0.0, 0.0, 0.0), refraction)
    points = cam.frame.geodetic_to_ned(
        [r["lat_deg"] for r in rows], [r["lon_deg"] for r in rows], [r["alt_m"] for r in rows]
    )
    pixels = np.array([(r["u_px"], r["v_px"]) for r in rows])
    result = resect(cam, points, pixels, fit=names)
    yaw, pitch, roll = result.attitude_deg
    _check_finite({"attitude": (yaw, pitch, roll), "rmse_px": result.rmse_px}, ("attitude", "rmse_px"), "--gcps")
    report = {
        "yaw_deg": yaw, "pitch_deg": pitch, "roll_deg": roll,
        "fitted": result.fitted, "rmse_px": result.rmse_px, "converged": result.converged,
        "points": [
            {"u_px": u, "v_px": v, "du_px": du, "dv_px": dv, "residual_px": float(np.hypot(du, dv)), "inlier": bool(ok)}
            for (u, v), (du, dv), ok in zip(pixels, result.residuals_px, result.inlier)
        ],
    }
    if json_out:
        typer.echo(dumps_json(report))
        return
    typer.echo(f"attitude  yaw {yaw:.4f} deg, pitch {pitch:.4f} deg, roll {roll:.4f} deg")
    for key, value in result.fitted.items():
        typer.echo(f"fitted    {key} = {value:.6g}")
    typer.echo(f"{'u_px':>10} {'v_px':>10} {'du_px':>8} {'dv_px':>8}")
    for p in report["points"]:
        flag = "" if p["inlier"] else "  outlier"
        typer.echo(f"{p['u_px']:>10.2f} {p['v_px']:>10.2f} {p['du_px']:>8.3f} {p['dv_px']:>8.3f}{flag}")
    typer.echo(f"RMSE      {result.rmse_px:.3f} px over {len(rows)} points")
