"""The options every command shares, written once (the rules: docs/cli.md).

Each ``*_option()`` returns a ``typer.Option`` to use as a parameter default; the matching
``parse_*``/``load_*`` turns its text into checked values, raising BadInputError that names
the flag (the CLI prints it as one line and exits 2). A command adopts them like this::

    from seacam.cli import options as opt

    @app.command("locate")
    def locate(camera: str = opt.camera_option(),
               position: str = opt.position_option(),
               camera_attitude_deg: Optional[str] = opt.camera_attitude_option(),
               attitude_deg: Optional[str] = opt.legacy_attitude_option(),
               refraction: float = opt.refraction_option(),
               out: Optional[Path] = opt.out_option("CSV of the results."),
               force: bool = opt.force_option(),
               json_out: bool = opt.json_option()):
        spec = opt.load_camera_option(camera)
        lat, lon, alt = opt.parse_position(position)
        roll, pitch, yaw = opt.pick_camera_attitude(camera_attitude_deg, attitude_deg)

Numbers with a unit get :func:`number_option` (a checked closed range, shown in the help,
NaN and infinities refused). An old spelling of the same meaning stays accepted, hidden,
through the :func:`old_spellings` decorator of the command; one whose meaning differs
(``--attitude-deg`` YAW,PITCH,ROLL) is a hidden option of its own, converted in code.
"""

from __future__ import annotations

import contextlib
import functools
import inspect
import math
import typing
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, Iterator, Optional

import typer

from seacam.errors import BadInputError
from seacam.io.batch import BatchInterrupted, BatchOptions, check_batch_options
from seacam.geometry import DEFAULT_REFRACTION
from seacam.validate import in_range, interval_text

__all__ = [
    "parse_numbers", "check_number", "number_option", "old_spellings", "respell", "alias",
    "DSM_SURFACE_HELP", "DSM_SURFACE_CHOICES", "dsm_surface_choice", "dsm_option", "dsm_surface_option",
    "CAMERA_HELP", "camera_option", "load_camera_option",
    "POSITION_HELP", "position_option", "parse_position", "MAX_ALTITUDE_M",
    "refraction_option", "REFRACTION_RANGE",
    "camera_attitude_option", "legacy_attitude_option", "body_attitude_option", "mount_option",
    "lever_arm_option", "parse_attitude", "pick_camera_attitude", "parse_lever_arm",
    "out_option", "out_dir_option", "plot_option", "force_option", "json_option", "seed_option",
    "choice", "plot_path", "read_table", "option_group", "PoseOptions", "pose_options", "posed_camera",
    "frame_pose_options", "frame_poses",
]

#: The highest camera (or body) position accepted, metres above mean sea level: above any
#: aircraft or aerostat the thesis considers, low enough that the sea-level maths stays exact.
MAX_ALTITUDE_M = 100_000.0
#: Refraction coefficient k: the effective earth radius R / (1 - k) must stay finite.
REFRACTION_RANGE = (-1.0, 0.99)

DSM_SURFACE_CHOICES = ("auto", "area", "point", "bilinear")
DSM_SURFACE_HELP = ("What the DSM's values are: auto (the file's AREA_OR_POINT tag; .hgt tiles: point), "
                    "area (cell means) or point (heights at cell centres), both drawn as a cubic spline, "
                    "or bilinear (drawn as stored, the thesis's way).")
CAMERA_HELP = "Camera: a built-in name (seacam camera list) or a camera TOML file."
POSITION_HELP = ("Camera LAT,LON,ALT: latitude and longitude in degrees (WGS84), altitude in metres "
                 "above mean sea level.")


# ----------------------------------------------------------------------------- numbers
def parse_numbers(option: str, text: str, count: int) -> tuple[float, ...]:
    """'1.5,2,3' -> (1.5, 2.0, 3.0); exactly ``count`` finite numbers or BadInputError."""
    parts = [p.strip() for p in str(text).split(",")]
    if len(parts) != count:
        raise BadInputError(option, f"needs {count} comma-separated numbers, got {text!r}")
    values = []
    for part in parts:
        try:
            value = float(part)
        except ValueError:
            raise BadInputError(option, f"{part!r} is not a number (in {text!r})") from None
        if not math.isfinite(value):
            raise BadInputError(option, f"must be finite, got {text!r}")
        values.append(value)
    return tuple(values)


def check_number(flag: str, value, low: float | None = None, high: float | None = None,
                 *, open_low: bool = False) -> Any:
    """``value`` if it is a finite number in [low, high] (``(low, high]`` with ``open_low``);
    None passes. BadInputError naming ``flag`` otherwise (:func:`seacam.validate.in_range`)."""
    if value is not None:
        in_range(flag, value, low, high, open_low=open_low)
    return value


def number_option(default, flag: str, help: str, low: float | None = None, high: float | None = None,
                  *, open_low: bool = False, hidden: bool = False, metavar: str | None = None):
    """A number option checked into [low, high] (``(low, high]`` with ``open_low``); the
    range is appended to ``help``. ``default`` ``...`` makes it required."""
    def check(value):
        return check_number(flag, value, low, high, open_low=open_low)

    text = f"{help} Range {interval_text(low, high, open_low)}."
    return typer.Option(default, flag, help=text, callback=check, hidden=hidden, metavar=metavar)


def old_spellings(mapping: dict[str, str]):
    """Decorator of a command function: its hidden old option spellings, ``{old: new}``
    (same meaning, e.g. ``{"--altitude": "--altitude-m"}``). :func:`respell` turns them
    into the new ones before parsing, so they are accepted and never shown in --help."""
    def mark(function):
        function.old_spellings = dict(mapping)
        return function
    return mark


def respell(root, args: list[str]) -> list[str]:
    """``args`` with the old spellings of the command they invoke (:func:`old_spellings`)
    replaced by the new ones (``--old VALUE`` and ``--old=VALUE``; nothing after ``--``)."""
    node, start = root, 0
    while getattr(node, "commands", None) and start < len(args):
        token = args[start]
        start += 1
        if token.startswith("-"):
            continue
        node = node.commands.get(token)
        if node is None:
            return list(args)
    callback = getattr(node, "callback", None)
    mapping = getattr(callback, "old_spellings", None) or getattr(getattr(callback, "__wrapped__", None),
                                                                  "old_spellings", None)
    if not mapping:
        return list(args)
    out = list(args[:start])
    rest = iter(args[start:])
    for token in rest:
        if token == "--":
            out += [token, *rest]
            break
        name, equals, value = token.partition("=")
        if name in mapping:
            token = mapping[name] + equals + value
        out.append(token)
    return out


def alias(value, old_value, flag: str, old_flag: str, default=None, required: bool = False):
    """The value of ``flag`` or of its hidden old spelling ``old_flag`` (not both);
    ``default`` if neither, BadInputError if neither and ``required``."""
    if value is not None and old_value is not None:
        raise BadInputError(flag, f"give {flag} or its old spelling {old_flag}, not both")
    if value is None:
        value = old_value
    if value is None:
        if required:
            raise BadInputError(flag, "missing (required)")
        return default
    return value


def choice(flag: str, value: str, choices) -> str:
    """``value`` if it is one of ``choices``; BadInputError naming ``flag`` otherwise."""
    if value not in choices:
        raise BadInputError(flag, f"must be one of {', '.join(choices)}, got {value!r}")
    return value


def seed_option(default: int = 0):
    """``--seed``: the base of the seeded random generators (reproducible runs)."""
    return number_option(default, "--seed", "Base seed of the random generators.", 0, 2**63 - 1)


# ----------------------------------------------------------------------------- camera, DSM
def camera_option(required: bool = True, help: str = CAMERA_HELP):
    """``--camera NAME|FILE.toml``."""
    return typer.Option(... if required else None, "--camera", help=help, metavar="NAME|FILE.toml")


def load_camera_option(value: str, flag: str = "--camera"):
    """The CameraSpec ``--camera`` names; every failure (unknown name, unreadable or
    non-UTF-8 file, bad field) is a BadInputError naming the flag or the file field."""
    from seacam.geometry import load_camera

    try:
        return load_camera(value)
    except UnicodeDecodeError as error:
        raise BadInputError(flag, f"{value} is not UTF-8 text (byte {error.start})") from None
    except BadInputError as error:
        if error.field == "camera":  # the library names its argument; the user typed the flag
            raise BadInputError(flag, error.problem, error.where) from None
        raise


def dsm_option(required: bool = True):
    """``--dsm FILE``: a GeoTIFF (any CRS) or an SRTM .hgt tile, heights in metres above
    mean sea level."""
    return typer.Option(... if required else None, "--dsm", metavar="FILE",
                        help="DSM: GeoTIFF (any CRS) or SRTM .hgt tile, heights in metres above mean sea level.")


def dsm_surface_choice(value: str) -> str:
    """The ``--dsm-surface`` value, checked (auto, area, point or bilinear)."""
    return choice("--dsm-surface", value, DSM_SURFACE_CHOICES)


def dsm_surface_option():
    """``--dsm-surface auto|area|point|bilinear`` (checked as it is parsed)."""
    return typer.Option("auto", "--dsm-surface", help=DSM_SURFACE_HELP, callback=dsm_surface_choice,
                        metavar="|".join(DSM_SURFACE_CHOICES))


# ----------------------------------------------------------------------------- position
def position_option(required: bool = True, help: str = POSITION_HELP):
    """``--position LAT,LON,ALT`` (degrees, degrees, metres above mean sea level)."""
    return typer.Option(... if required else None, "--position", help=help, metavar="LAT,LON,ALT")


def parse_position(text: str, flag: str = "--position") -> tuple[float, float, float]:
    """(lat_deg, lon_deg, alt_m) of ``LAT,LON,ALT``: latitude in [-90, 90], longitude in
    [-180, 360], altitude above mean sea level in (0, MAX_ALTITUDE_M]."""
    lat, lon, alt = parse_numbers(flag, text, 3)
    check_number(f"{flag} latitude", lat, -90.0, 90.0)
    check_number(f"{flag} longitude", lon, -180.0, 360.0)
    check_number(f"{flag} altitude", alt, 0.0, MAX_ALTITUDE_M, open_low=True)
    return lat, lon, alt


def refraction_option():
    """``--refraction K``: the atmospheric refraction coefficient."""
    return number_option(DEFAULT_REFRACTION, "--refraction",
                         "Refraction coefficient k (0: none; 0.13 is a standard atmosphere).",
                         *REFRACTION_RANGE)


# ----------------------------------------------------------------------------- attitudes
def camera_attitude_option():
    """``--camera-attitude-deg ROLL,PITCH,YAW`` (thesis eq. 3.7)."""
    return typer.Option(None, "--camera-attitude-deg", metavar="ROLL,PITCH,YAW",
                        help="Camera attitude ROLL,PITCH,YAW, degrees (eq. 3.7): roll about the optical "
                             "axis, pitch of the optical axis (up +, nadir -90), yaw clockwise from north.")


def legacy_attitude_option():
    """The hidden old ``--attitude-deg YAW,PITCH,ROLL`` (its old order)."""
    return typer.Option(None, "--attitude-deg", hidden=True,
                        help="Old spelling: camera YAW,PITCH,ROLL (note the order).")


def body_attitude_option():
    """``--body-attitude-deg ROLL,PITCH,YAW`` of the aircraft in NED."""
    return typer.Option(None, "--body-attitude-deg", metavar="ROLL,PITCH,YAW",
                        help="Aircraft attitude ROLL,PITCH,YAW in NED, degrees.")


def mount_option():
    """``--mount-deg ROLL,PITCH,YAW`` of the camera relative to the body."""
    return typer.Option(None, "--mount-deg", metavar="ROLL,PITCH,YAW",
                        help="Camera mount ROLL,PITCH,YAW relative to the body, degrees (nadir: 0,-90,0).")


def lever_arm_option():
    """``--lever-arm-m X,Y,Z`` of the camera in body axes."""
    return typer.Option(None, "--lever-arm-m", metavar="X,Y,Z",
                        help="Camera position X,Y,Z in body axes (forward, right, down), metres; each within 100 m.")


def parse_attitude(text: str, flag: str) -> tuple[float, float, float]:
    """(roll_deg, pitch_deg, yaw_deg) of ``ROLL,PITCH,YAW``: pitch in [-90, 90], roll and
    yaw in [-360, 360]."""
    roll, pitch, yaw = parse_numbers(flag, text, 3)
    check_number(f"{flag} roll", roll, -360.0, 360.0)
    check_number(f"{flag} pitch", pitch, -90.0, 90.0)
    check_number(f"{flag} yaw", yaw, -360.0, 360.0)
    return roll, pitch, yaw


def pick_camera_attitude(camera_attitude_deg: Optional[str], attitude_deg: Optional[str],
                         required: bool = True) -> Optional[tuple[float, float, float]]:
    """(roll_deg, pitch_deg, yaw_deg) from ``--camera-attitude-deg R,P,Y`` or its hidden old
    spelling ``--attitude-deg Y,P,R`` (not both); None if neither and not ``required``."""
    if camera_attitude_deg is not None and attitude_deg is not None:
        raise BadInputError("--camera-attitude-deg", "give it or the old --attitude-deg, not both")
    if camera_attitude_deg is not None:
        return parse_attitude(camera_attitude_deg, "--camera-attitude-deg")
    if attitude_deg is not None:
        yaw, pitch, roll = parse_numbers("--attitude-deg", attitude_deg, 3)
        return parse_attitude(f"{roll},{pitch},{yaw}", "--attitude-deg")
    if required:
        raise BadInputError("--camera-attitude-deg", "missing (required)")
    return None


def parse_lever_arm(text: Optional[str], flag: str = "--lever-arm-m") -> tuple[float, float, float]:
    """(x_m, y_m, z_m) of ``X,Y,Z`` in body axes, each within 100 m; (0, 0, 0) for None."""
    if text is None:
        return 0.0, 0.0, 0.0
    arm = parse_numbers(flag, text, 3)
    for axis, value in zip("XYZ", arm):
        check_number(f"{flag} {axis}", value, -100.0, 100.0)
    return arm


# ----------------------------------------------------------------------------- outputs
def out_option(help: str, required: bool = False, flag: str = "--out"):
    """``--out FILE`` of a command that writes one result."""
    return typer.Option(... if required else None, flag, help=help, metavar="FILE", dir_okay=False)


def out_dir_option(help: str, required: bool = False):
    """``--out DIR`` of a command that writes several files into a folder."""
    return typer.Option(... if required else None, "--out", help=help, metavar="DIR", file_okay=False)


def plot_option(help: str = "Also draw the result as a PNG picture (one file)."):
    """``--plot FILE.png``: always one picture file."""
    return typer.Option(None, "--plot", help=help, metavar="FILE.png", dir_okay=False)


def force_option():
    """``--force``: overwrite existing outputs."""
    return typer.Option(False, "--force", help="Overwrite existing outputs.")


def json_option():
    """``--json``: machine-readable output on stdout."""
    return typer.Option(False, "--json", help="Print machine-readable JSON on stdout.")


def plot_path(value: Optional[Path]) -> Optional[Path]:
    """``--plot`` as given, with ``.png`` added when it has no suffix (``--plot fp`` writes
    ``fp.png``, which is then what --force protects)."""
    if value is None:
        return None
    value = Path(value)
    if value.suffix.lower() != ".png":
        if value.suffix:
            raise BadInputError("--plot", f"must be a .png file, got {value.name}")
        value = value.with_suffix(".png")
    return value


# ----------------------------------------------------------------------------- input tables
def read_table(path: Path, flag: str, required: list[str], text: tuple[str, ...] = ()) -> list[dict]:
    """:func:`seacam.io.read_csv_rows` of the CSV a flag names: a problem with the whole file
    (missing, not UTF-8) names the flag, a bad cell its column, file and line."""
    from seacam.io import read_csv_rows

    try:
        return read_csv_rows(path, required, text)
    except BadInputError as error:
        if error.field == str(path):
            raise BadInputError(flag, error.problem, str(path)) from None
        raise


# ----------------------------------------------------------------------------- option groups
def option_group(name: str, record: type, options: dict):
    """A decorator that gives a command the options ``{field: typer.Option}`` of the
    dataclass ``record`` and passes their values as one ``record`` in the parameter
    ``name`` (which the command declares, with any default, where the options go).

    One block of options then stands once for every command that takes it (typer reads
    the signature; this one is the command's with ``name`` replaced by the options).
    """
    names = [f.name for f in fields(record)]
    if sorted(names) != sorted(options):
        raise TypeError(f"option_group {name}: options {sorted(options)} differ from {record.__name__}'s fields")
    hints = typing.get_type_hints(record)  # the fields' types, not their text

    def decorate(function):
        signature = inspect.signature(function)
        if name not in signature.parameters:
            raise TypeError(f"{function.__name__} has no parameter {name!r} for its {record.__name__}")
        parameters = []
        for parameter in signature.parameters.values():
            if parameter.name == name:
                parameters += [inspect.Parameter(field, inspect.Parameter.KEYWORD_ONLY, default=options[field],
                                                 annotation=hints[field]) for field in names]
            else:
                parameters.append(parameter.replace(kind=inspect.Parameter.KEYWORD_ONLY))

        @functools.wraps(function)
        def command(**values):
            group = record(**{field: values.pop(field) for field in names})
            return function(**{name: group}, **values)

        command.__signature__ = signature.replace(parameters=parameters)
        return command

    return decorate


@dataclass(frozen=True)
class PoseOptions:
    """The pose options as typed: ``--position`` with either the camera's attitude or the
    body's with its mount and lever arm, or a pose source (``--poses`` with ``--frame`` or
    ``--time-s``, ``--ulog`` with ``--time-s``, ``--photo``); :func:`posed_camera` checks
    and combines them."""

    position: Optional[str] = None
    camera_attitude_deg: Optional[str] = None
    attitude_deg: Optional[str] = None
    body_attitude_deg: Optional[str] = None
    mount_deg: Optional[str] = None
    lever_arm_m: Optional[str] = None
    poses: Optional[Path] = None
    frame: Optional[str] = None
    time_s: Optional[float] = None
    ulog: Optional[Path] = None
    photo: Optional[Path] = None

    @property
    def from_source(self) -> bool:
        """Whether the pose comes from a pose table, a flight log or a photo."""
        return self.poses is not None or self.ulog is not None or self.photo is not None


#: ``@pose_options`` on a command with a parameter ``pose: PoseOptions``: --position,
#: --camera-attitude-deg (and the hidden --attitude-deg), --body-attitude-deg, --mount-deg,
#: --lever-arm-m, and the pose sources --poses/--frame/--time-s, --ulog, --photo.
pose_options = option_group("pose", PoseOptions, {
    "position": position_option(False, POSITION_HELP + " (Or the pose from --poses, --ulog or --photo.)"),
    "camera_attitude_deg": camera_attitude_option(),
    "attitude_deg": legacy_attitude_option(),
    "body_attitude_deg": body_attitude_option(),
    "mount_deg": mount_option(),
    "lever_arm_m": lever_arm_option(),
    "poses": typer.Option(None, "--poses", metavar="FILE.csv",
                          help="Per-frame pose CSV (docs/poses.md; alt_m above mean sea level)."),
    "frame": typer.Option(None, "--frame", metavar="NAME", help="The frame (file name) to take from --poses."),
    "time_s": number_option(None, "--time-s", "Time to interpolate --poses or --ulog at, seconds (the table's clock)."),
    "ulog": typer.Option(None, "--ulog", metavar="FILE.ulg",
                         help="PX4 flight log (.ulg) to take the pose from, with --time-s."),
    "photo": typer.Option(None, "--photo", metavar="FILE.jpg", help="Drone photo whose EXIF/XMP tags give the pose."),
})


def posed_camera(spec, pose: PoseOptions, refraction: float):
    """The Camera of ``spec`` at the pose the options give: a pose source (--poses,
    --ulog, --photo; seacam.geometry.poses), or --position and either
    --camera-attitude-deg (or its old --attitude-deg) or --body-attitude-deg with
    --mount-deg and --lever-arm-m. Errors name the flag."""
    from seacam.geometry.camera import Camera
    from seacam.geometry.orientation import Mount, body_attitude, camera_attitude

    if pose.from_source:
        from seacam.geometry.poses import camera_from_sources

        for flag, value in (("--position", pose.position), ("--camera-attitude-deg", pose.camera_attitude_deg),
                            ("--attitude-deg", pose.attitude_deg), ("--body-attitude-deg", pose.body_attitude_deg),
                            ("--lever-arm-m", pose.lever_arm_m)):
            if value is not None:
                raise BadInputError(flag, "the pose comes from --poses/--ulog/--photo: leave it out")
        mount = None if pose.mount_deg is None else parse_attitude(pose.mount_deg, "--mount-deg")
        return camera_from_sources(spec, refraction, poses=pose.poses, frame=pose.frame, time_s=pose.time_s,
                                   ulog=pose.ulog, mount_deg=mount, photo=pose.photo)
    if pose.frame is not None or pose.time_s is not None:
        raise BadInputError("--frame/--time-s", "go with --poses or --ulog")
    if pose.position is None:
        raise BadInputError("--position", "give the camera's position (or --poses, --ulog or --photo)")
    lat, lon, alt = parse_position(pose.position)
    camera_given = pose.camera_attitude_deg is not None or pose.attitude_deg is not None
    if camera_given == (pose.body_attitude_deg is not None):
        raise BadInputError("--camera-attitude-deg/--body-attitude-deg", "give exactly one of the two")
    if camera_given:
        if pose.mount_deg or pose.lever_arm_m:
            raise BadInputError("--mount-deg", "goes with --body-attitude-deg, not --camera-attitude-deg")
        roll, pitch, yaw = pick_camera_attitude(pose.camera_attitude_deg, pose.attitude_deg)
        return Camera.from_pose(spec, lat, lon, alt, camera_attitude(yaw, pitch, roll), refraction)
    roll, pitch, yaw = parse_attitude(pose.body_attitude_deg, "--body-attitude-deg")
    m_roll, m_pitch, m_yaw = parse_attitude(pose.mount_deg or "0,0,0", "--mount-deg")
    mount = Mount.from_angles_deg(m_yaw, m_pitch, m_roll, parse_lever_arm(pose.lever_arm_m))
    return Camera.from_body_pose(spec, lat, lon, alt, body_attitude(roll, pitch, yaw), mount, refraction)


def _refused(flag: str):
    """A hidden option a command takes only to refuse it with its reason (:func:`frame_poses`)."""
    return typer.Option(None, flag, hidden=True)


#: ``@frame_pose_options``: the pose options of a command that works through frames and
#: finds their attitude (:func:`frame_poses`): --position for all frames, or per frame from
#: --poses or --ulog (with --mount-deg), --time-s the table-clock time of a video's start.
#: The attitude options and --frame/--photo are hidden and refused with their reason.
frame_pose_options = option_group("pose", PoseOptions, {
    "position": position_option(False, POSITION_HELP + " The same for every frame (or per frame: --poses, --ulog)."),
    "camera_attitude_deg": _refused("--camera-attitude-deg"),
    "attitude_deg": _refused("--attitude-deg"),
    "body_attitude_deg": _refused("--body-attitude-deg"),
    "mount_deg": typer.Option(None, "--mount-deg", metavar="ROLL,PITCH,YAW",
                              help="With --ulog: the camera mount ROLL,PITCH,YAW relative to the body, degrees."),
    "lever_arm_m": _refused("--lever-arm-m"),
    "poses": typer.Option(None, "--poses", metavar="FILE.csv",
                          help="Per-frame pose CSV (docs/poses.md; alt_m above mean sea level): each frame's "
                               "position, by file name or, for a video's frames, by time."),
    "frame": _refused("--frame"),
    "time_s": number_option(None, "--time-s", "Time of a video's first frame on the clock of --poses or --ulog, "
                                              "seconds (default 0)."),
    "ulog": typer.Option(None, "--ulog", metavar="FILE.ulg",
                         help="PX4 flight log (.ulg): each frame's position at its time."),
    "photo": _refused("--photo"),
})

def frame_poses(pose: PoseOptions, finds: str):
    """The pose options of a command that works through frames and ``finds`` their attitude
    (or part of it): ``(position, table, time_offset_s)``, either the one --position
    (lat_deg, lon_deg, alt_m) of every frame or the PoseTable of --poses or --ulog (with
    --mount-deg) looked up per frame by name or time, where --time-s is the table-clock
    time of a video's first frame (default 0). The attitude options are refused: the
    command ``finds`` it. Errors name the flag."""
    from seacam.io.poses import read_pose_table
    from seacam.io.ulog import read_ulog_poses

    for flag, value in (("--camera-attitude-deg", pose.camera_attitude_deg), ("--attitude-deg", pose.attitude_deg),
                        ("--body-attitude-deg", pose.body_attitude_deg), ("--lever-arm-m", pose.lever_arm_m)):
        if value is not None:
            raise BadInputError(flag, f"this command finds {finds}: leave it out")
    if pose.photo is not None:
        raise BadInputError("--photo", "gives one photo's pose; give a sequence's with --poses or --ulog")
    if pose.frame is not None:
        raise BadInputError("--frame", "each frame is looked up by its own name; leave it out")
    given = [flag for flag, value in (("--position", pose.position), ("--poses", pose.poses), ("--ulog", pose.ulog))
             if value is not None]
    if len(given) > 1:
        raise BadInputError("--position/--poses/--ulog", f"give one, got {' and '.join(given)}")
    if pose.mount_deg is not None and pose.ulog is None:
        raise BadInputError("--mount-deg", "goes with --ulog (a pose table carries its own mount)")
    offset = 0.0 if pose.time_s is None else float(pose.time_s)
    if pose.time_s is not None and pose.position is not None:
        raise BadInputError("--time-s", "goes with --poses or --ulog")
    if pose.poses is not None:
        return None, _pose_source(read_pose_table, "--poses", pose.poses), offset
    if pose.ulog is not None:
        mount = None if pose.mount_deg is None else parse_attitude(pose.mount_deg, "--mount-deg")
        return None, _pose_source(lambda path: read_ulog_poses(path, mount), "--ulog", pose.ulog), offset
    return None if pose.position is None else parse_position(pose.position), None, offset


def _pose_source(read, flag: str, path: Path):
    """``read(path)``; a problem with the whole file (missing, not UTF-8) names ``flag``."""
    try:
        return read(path)
    except UnicodeDecodeError as error:
        raise BadInputError(flag, f"{path} is not UTF-8 text (byte {error.start})") from None
    except BadInputError as error:
        if error.field == str(path):
            raise BadInputError(flag, error.problem, str(path)) from None
        raise


MAX_WORKERS = 1024


def workers_option(items: str = "frames"):
    """``--workers N``: a local Dask cluster of N single-thread processes for a batch's items."""
    return number_option(None, "--workers", f"Run the {items} on a local Dask cluster of this many single-thread "
                         "worker processes (default: one after the other in this process); the rows are the same.",
                         1, MAX_WORKERS)


def scheduler_option(items: str = "frames"):
    """``--scheduler ADDRESS`` of an existing Dask cluster."""
    return typer.Option(None, "--scheduler", metavar="ADDRESS",
                        help=f"Run the {items} on an existing Dask cluster at this address (tcp://host:8786); its "
                             "workers must have seacam and see the input files.")


def batch_options(workers: Optional[int], scheduler: Optional[str], force: bool, label: str,
                  progress: bool = True) -> BatchOptions:
    """The batch runner's options from ``--workers``, ``--scheduler``, ``--force``, checked."""
    options = BatchOptions(workers=workers, scheduler=scheduler, force=force, progress=progress, label=label)
    check_batch_options(options)
    return options


@contextlib.contextmanager
def interruption_reported() -> Iterator[None]:
    """Ctrl-C in a batch: one line saying how far it got (its tables and manifest are
    kept), then exit code 130."""
    try:
        yield
    except BatchInterrupted as stop:
        typer.echo(f"seacam: {stop}", err=True)
        raise typer.Exit(130) from None
