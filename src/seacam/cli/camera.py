"""``seacam camera``: look at a camera, where its pixels fall on the sea, where points
fall in its image, and its attitude from ground control points."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Optional

import numpy as np
import typer

from seacam.cli.options import parse_numbers
from seacam.io import atomic_write_text, check_writable, csv_text, dumps_json, read_csv_rows
from seacam.errors import BadInputError
from seacam.geometry.camera import Camera
from seacam.geometry.footprint import footprint_report
from seacam.geometry.cameras import CameraSpec, load_camera
from seacam.geometry.earth import DEFAULT_REFRACTION
from seacam.geometry.orientation import Mount, body_attitude, camera_attitude
from seacam.geometry.poses import camera_from_sources
from seacam.geometry.resection import FITTABLE, resect
from seacam.validate import in_range, positive

app = typer.Typer(help="Camera geometry: fields of view, footprints, pixels <-> positions.",
                  no_args_is_help=True)

_JSON = typer.Option(False, "--json", help="Machine-readable JSON on stdout.")
_REFRACTION = typer.Option(DEFAULT_REFRACTION, "--refraction", help="Refraction coefficient k (0: none).")


def _pose_camera(
    spec: CameraSpec,
    position: str,
    attitude_deg: Optional[str],
    body_attitude_deg: Optional[str],
    mount_deg: Optional[str],
    lever_arm_m: Optional[str],
    refraction: float,
) -> Camera:
    if position is None:
        raise BadInputError("--position", "give the camera's position (or --poses, --ulog or --photo)")
    lat, lon, alt = parse_numbers("--position", position, 3)
    in_range("--position latitude", lat, -90, 90)
    positive("--position altitude", alt)
    if (attitude_deg is None) == (body_attitude_deg is None):
        raise BadInputError("--attitude-deg/--body-attitude-deg", "give exactly one of the two")
    if attitude_deg is not None:
        if mount_deg or lever_arm_m:
            raise BadInputError("--mount-deg", "goes with --body-attitude-deg, not --attitude-deg")
        yaw, pitch, roll = parse_numbers("--attitude-deg", attitude_deg, 3)
        in_range("--attitude-deg pitch", pitch, -90, 90)
        return Camera.from_pose(spec, lat, lon, alt, camera_attitude(yaw, pitch, roll), refraction)
    roll, pitch, yaw = parse_numbers("--body-attitude-deg", body_attitude_deg, 3)
    in_range("--body-attitude-deg pitch", pitch, -90, 90)
    m_roll, m_pitch, m_yaw = parse_numbers("--mount-deg", mount_deg or "0,0,0", 3)
    in_range("--mount-deg pitch", m_pitch, -90, 90)
    arm = parse_numbers("--lever-arm-m", lever_arm_m or "0,0,0", 3)
    mount = Mount.from_angles_deg(m_yaw, m_pitch, m_roll, arm)
    return Camera.from_body_pose(spec, lat, lon, alt, body_attitude(roll, pitch, yaw), mount, refraction)


_POSITION = typer.Option(..., "--position", help="Camera (or body) LAT,LON,ALT: degrees, metres above the sea.")
_POSITION_OR_POSES = typer.Option(None, "--position", help="Camera (or body) LAT,LON,ALT: degrees, metres above "
                                  "mean sea level (or the pose from --poses, --ulog or --photo).")
_ATTITUDE = typer.Option(None, "--attitude-deg", help="Camera YAW,PITCH,ROLL (eq. 3.7), degrees.")
_BODY = typer.Option(None, "--body-attitude-deg", help="Aircraft ROLL,PITCH,YAW in NED, degrees.")
_MOUNT = typer.Option(None, "--mount-deg", help="Camera ROLL,PITCH,YAW relative to the body (nadir: 0,-90,0).")
_ARM = typer.Option(None, "--lever-arm-m", help="Camera position X,Y,Z in body axes, metres.")
_POSES = typer.Option(None, "--poses", help="Per-frame pose CSV (docs/poses.md; alt_m above mean sea level).")
_FRAME = typer.Option(None, "--frame", help="The frame (file name) to take from --poses.")
_TIME = typer.Option(None, "--time-s", help="Time to interpolate --poses or --ulog at, seconds (the table's clock).")
_ULOG = typer.Option(None, "--ulog", help="PX4 flight log (.ulg) to take the pose from, with --time-s.")
_PHOTO = typer.Option(None, "--photo", help="Drone photo whose EXIF/XMP tags give the pose.")


def _posed(spec: CameraSpec, refraction: float, position, attitude_deg, body_attitude_deg, mount_deg, lever_arm_m,
           poses: Optional[Path], frame: Optional[str], time_s: Optional[float], ulog: Optional[Path],
           photo: Optional[Path]) -> Camera:
    """The camera of the pose options (--poses, --ulog, --photo) or of --position and attitude."""
    if poses is None and ulog is None and photo is None:
        if frame is not None or time_s is not None:
            raise BadInputError("--frame/--time-s", "go with --poses or --ulog")
        return _pose_camera(spec, position, attitude_deg, body_attitude_deg, mount_deg, lever_arm_m, refraction)
    for flag, value in (("--position", position), ("--attitude-deg", attitude_deg),
                        ("--body-attitude-deg", body_attitude_deg), ("--lever-arm-m", lever_arm_m)):
        if value is not None:
            raise BadInputError(flag, "the pose comes from --poses/--ulog/--photo: leave it out")
    mount = None if mount_deg is None else parse_numbers("--mount-deg", mount_deg, 3)
    return camera_from_sources(spec, refraction, poses=poses, frame=frame, time_s=time_s, ulog=ulog,
                               mount_deg=mount, photo=photo)


@app.command("show")
def show(camera: str = typer.Argument(..., help="Built-in name or TOML file."), json_out: bool = _JSON) -> None:
    """Intrinsics, distortion and fields of view of a camera."""
    spec = load_camera(camera)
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
def footprint(
    camera: str = typer.Argument(..., help="Built-in name or TOML file."),
    altitude_m: float = typer.Option(..., "--altitude", help="Metres above the sea."),
    pitch_deg: float = typer.Option(-90.0, "--pitch-deg", help="Optical axis elevation (nadir -90)."),
    roll_deg: float = typer.Option(0.0, "--roll-deg", help="Roll about the optical axis."),
    lat_deg: float = typer.Option(60.0, "--lat-deg", help="Latitude (sets the earth's local radius)."),
    plot: Optional[Path] = typer.Option(None, "--plot", help="Write a map of the footprint (PNG)."),
    force: bool = typer.Option(False, "--force", help="Overwrite --plot."),
    json_out: bool = _JSON,
) -> None:
    """Ground resolution, footprint on the sea, and pixels on a buoy, head, pallet and boat."""
    spec = load_camera(camera)
    report = footprint_report(spec, altitude_m, pitch_deg, roll_deg, lat_deg)
    if plot is not None:
        from seacam.geometry.plots import plot_footprint

        check_writable(plot, force, "--plot")
        posed = Camera.from_pose(spec, lat_deg, 0.0, altitude_m, camera_attitude(0.0, pitch_deg, roll_deg))
        plot_footprint(posed, plot)
        report["plot"] = str(plot)
    if json_out:
        typer.echo(dumps_json(report))
        return
    typer.echo(f"{spec.name} at {altitude_m:g} m, pitch {pitch_deg:g} deg, roll {roll_deg:g} deg")
    typer.echo(f"  footprint       {report['footprint_area_km2']:.4f} km^2, "
               f"{report['footprint_nearest_m']:.1f}-{report['footprint_farthest_m']:.1f} m from the foot")
    top = report["top_edge_width_m"]
    typer.echo(f"  image edges     bottom {report['bottom_edge_width_m']:.1f} m wide, top "
               + (f"{top:.1f} m wide" if math.isfinite(top) else "above the horizon"))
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
        rows += [(r["u_px"], r["v_px"]) for r in read_csv_rows(pixels, ["u_px", "v_px"])]
    if not rows:
        raise BadInputError("--pixel/--pixels", "give at least one pixel")
    return np.array(rows, dtype=float)


@app.command("locate")
def locate(
    camera: str = typer.Option(..., "--camera", help="Built-in name or TOML file."),
    position: Optional[str] = _POSITION_OR_POSES,
    attitude_deg: Optional[str] = _ATTITUDE,
    body_attitude_deg: Optional[str] = _BODY,
    mount_deg: Optional[str] = _MOUNT,
    lever_arm_m: Optional[str] = _ARM,
    poses: Optional[Path] = _POSES,
    frame: Optional[str] = _FRAME,
    time_s: Optional[float] = _TIME,
    ulog: Optional[Path] = _ULOG,
    photo: Optional[Path] = _PHOTO,
    pixel: list[str] = typer.Option([], "--pixel", help="U,V pixel (column,row); repeatable."),
    pixels: Optional[Path] = typer.Option(None, "--pixels", help="CSV with u_px, v_px columns."),
    refraction: float = _REFRACTION,
    out: Optional[Path] = typer.Option(None, "--out", help="Write the results as CSV."),
    force: bool = typer.Option(False, "--force", help="Overwrite --out."),
    json_out: bool = _JSON,
) -> None:
    """Pixel -> latitude/longitude on the sea, distance and camera-to-object angle."""
    cam = _posed(load_camera(camera), refraction, position, attitude_deg, body_attitude_deg, mount_deg, lever_arm_m,
                 poses, frame, time_s, ulog, photo)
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
def project(
    camera: str = typer.Option(..., "--camera", help="Built-in name or TOML file."),
    position: Optional[str] = _POSITION_OR_POSES,
    attitude_deg: Optional[str] = _ATTITUDE,
    body_attitude_deg: Optional[str] = _BODY,
    mount_deg: Optional[str] = _MOUNT,
    lever_arm_m: Optional[str] = _ARM,
    poses: Optional[Path] = _POSES,
    frame: Optional[str] = _FRAME,
    time_s: Optional[float] = _TIME,
    ulog: Optional[Path] = _ULOG,
    photo: Optional[Path] = _PHOTO,
    point: list[str] = typer.Option([], "--point", help="LAT,LON,ALT of a point; repeatable."),
    points: Optional[Path] = typer.Option(None, "--points", help="CSV with lat_deg, lon_deg, alt_m."),
    refraction: float = _REFRACTION,
    out: Optional[Path] = typer.Option(None, "--out", help="Write the results as CSV."),
    force: bool = typer.Option(False, "--force", help="Overwrite --out."),
    json_out: bool = _JSON,
) -> None:
    """Latitude/longitude/altitude -> pixel, or 'behind camera' / 'outside image'."""
    cam = _posed(load_camera(camera), refraction, position, attitude_deg, body_attitude_deg, mount_deg, lever_arm_m,
                 poses, frame, time_s, ulog, photo)
    rows = [parse_numbers("--point", text, 3) for text in point]
    if points is not None:
        rows += [(r["lat_deg"], r["lon_deg"], r["alt_m"]) for r in read_csv_rows(points, ["lat_deg", "lon_deg", "alt_m"])]
    if not rows:
        raise BadInputError("--point/--points", "give at least one point")
    lla = np.array(rows, dtype=float)
    for lat in lla[:, 0]:
        in_range("latitude", lat, -90, 90)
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
    camera: str = typer.Option(..., "--camera", help="Built-in name or TOML file."),
    position: str = _POSITION,
    gcps: Path = typer.Option(..., "--gcps", help="CSV: lat_deg, lon_deg, alt_m, u_px, v_px."),
    fit: str = typer.Option("", "--fit", help="Also fit: focal, k1 (comma-separated)."),
    refraction: float = _REFRACTION,
    json_out: bool = _JSON,
) -> None:
    """Camera attitude (and optionally focal length, k1) from ground control points."""
    spec = load_camera(camera)
    lat, lon, alt = parse_numbers("--position", position, 3)
    in_range("--position latitude", lat, -90, 90)
    positive("--position altitude", alt)
    names = tuple(name.strip() for name in fit.split(",") if name.strip())
    for name in names:
        if name not in FITTABLE:
            raise BadInputError("--fit", f"unknown parameter {name!r} (choose from {', '.join(FITTABLE)})")
    rows = read_csv_rows(gcps, ["lat_deg", "lon_deg", "alt_m", "u_px", "v_px"])
    if len(rows) < 3:
        raise BadInputError("--gcps", f"need at least 3 ground control points, got {len(rows)}", str(gcps))
    cam = Camera.from_pose(spec, lat, lon, alt, camera_attitude(0.0, 0.0, 0.0), refraction)
    points = cam.frame.geodetic_to_ned(
        [r["lat_deg"] for r in rows], [r["lon_deg"] for r in rows], [r["alt_m"] for r in rows]
    )
    pixels = np.array([(r["u_px"], r["v_px"]) for r in rows])
    result = resect(cam, points, pixels, fit=names)
    yaw, pitch, roll = result.attitude_deg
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
