"""Sea scenes: what is where, how the sea and sky look, and how the camera moves.

A scene is a TOML file (format in docs/sim.md) or the equivalent :class:`SeaScene`.
Positions are in the local north-east-down frame whose origin is ``lat_deg``,
``lon_deg`` at sea level; ``north_m``/``east_m`` are ground distances along the sea.
Every error names the file's field, e.g. ``objects[2].length_m: must be > 0``.

Objects are built of parts (:class:`Part`): prisms standing on the sea (a footprint
polygon and a height) or spheres, each with a colour (visible) and a temperature over
the sea's (thermal), so that a person's head is warmer than the suit and a boat's
engine warmer than its hull (thesis 6.1).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from datetime import datetime, timezone
from importlib import resources
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from seacam.errors import BadInputError
from seacam.geometry import (
    Camera,
    CameraSpec,
    LocalFrame,
    camera_attitude,
    load_camera,
    sphere_point_ned,
)
from seacam.geometry.earth import DEFAULT_REFRACTION, local_radius_m
from seacam.io import read_csv_rows
from seacam.sim.sensor import SensorModel
from seacam.sim.sun import sun_position_deg

__all__ = ["SeaState", "Sky", "Haze", "Vibration", "Track", "PoseTable", "SceneObject", "Part", "SeaScene",
           "object_parts", "load_scene", "parse_scene", "scene_names", "OBJECT_CLASSES", "COLOURS"]

OBJECT_CLASSES = ("boat", "pallet", "person", "buoy", "ice", "polygon")
PERSON_POSES = ("floating", "swimming", "upright")
COLOURS = {  # linear reflectance in R, G, B
    "red": (0.55, 0.04, 0.03), "yellow": (0.75, 0.6, 0.05), "orange": (0.8, 0.25, 0.03), "white": (0.8, 0.8, 0.78),
    "grey": (0.35, 0.36, 0.37), "black": (0.04, 0.04, 0.04), "wood": (0.45, 0.33, 0.2), "ice": (0.78, 0.82, 0.85),
}


# ----------------------------------------------------------------------------- parts of a scene
@dataclass(frozen=True)
class SeaState:
    """Wind sea. ``fetch_m`` None = fully developed (Pierson-Moskowitz), else JONSWAP;
    ``significant_wave_height_m`` rescales the spectrum; ``temperature_c`` the water's."""

    wind_speed_mps: float = 5.0
    wind_from_deg: float = 270.0
    fetch_m: float | None = None
    significant_wave_height_m: float | None = None
    temperature_c: float = 8.0
    whitecaps: bool = True


@dataclass(frozen=True)
class Sky:
    """Sky colours (linear RGB at the zenith and at the horizon), broken clouds, and the
    LWIR sky: effective brightness temperatures of the clear zenith and of the cloud base."""

    zenith_rgb: tuple = (0.18, 0.32, 0.62)
    horizon_rgb: tuple = (0.62, 0.7, 0.8)
    cloud_fraction: float = 0.4
    cloud_cell_m: float = 300.0
    clear_sky_temperature_c: float = -35.0
    cloud_temperature_c: float = 2.0
    cloud_height_m: float = 1500.0
    air_temperature_c: float | None = None  # LWIR sky at the horizon; None: the sea's - 3 K
    lwir_extinction_per_km: float = 0.05  # 8-14 um: ~0.6 transmission over 10 km of sea air


@dataclass(frozen=True)
class Haze:
    """Meteorological visibility (Koschmieder: extinction 3.912 / V) and the haze colour."""

    visibility_km: float = 30.0
    rgb: tuple = (0.7, 0.75, 0.8)


@dataclass(frozen=True)
class Vibration:
    """A sinusoidal rotation of the camera about one of its axes (thesis 2.2.2):
    ``pitch`` moves the image up and down, ``yaw`` sideways, ``roll`` about the centre."""

    axis: str
    amplitude_rad: float
    frequency_hz: float
    phase_rad: float = 0.0


@dataclass(frozen=True)
class Track:
    """A straight (``turn_rate_deg_s`` 0) or turning flight at constant speed and altitude.

    The camera's attitude is (roll, pitch, yaw relative to the track's heading); smooth
    random attitude noise of ``attitude_noise_deg`` std per axis and the vibrations add
    to it, as rotations about the camera's own axes.
    """

    start_north_m: float = 0.0
    start_east_m: float = 0.0
    altitude_m: float = 100.0
    climb_mps: float = 0.0
    speed_mps: float = 0.0
    heading_deg: float = 0.0
    turn_rate_deg_s: float = 0.0
    camera_attitude_deg: tuple = (0.0, -90.0, 0.0)
    attitude_noise_deg: tuple = (0.0, 0.0, 0.0)
    vibration: tuple = ()


@dataclass(frozen=True)
class PoseTable:
    """Per-frame poses: times (N,), positions (N, 3) NED and camera attitudes (N rotations)."""

    time_s: np.ndarray
    position_ned: np.ndarray
    ned_from_camera: Rotation


@dataclass(frozen=True)
class Part:
    """A piece of an object: ``outline_m`` (M, 2) north/east offsets of a prism's footprint
    from the object's foot, rising ``height_m`` (a sphere: centre offset (1, 2), radius
    ``radius_m``, centre ``height_m`` above the sea); its colour and warmth."""

    name: str
    kind: str  # "prism" or "sphere"
    outline_m: np.ndarray
    height_m: float
    rgb: tuple
    delta_t_k: float
    radius_m: float = 0.0


@dataclass(frozen=True)
class SceneObject:
    """An object floating at the sea surface.

    ``cls`` one of OBJECT_CLASSES; position of its foot at time 0, its heading (its
    length along it), drift (speed and the direction it drifts to); ``size_m``
    (length, width, height) overriding the class's; ``poses`` a person's sequence,
    one every ``pose_period_s``; ``outline_m`` the polygon of ice and user polygons.
    """

    cls: str
    north_m: float
    east_m: float
    heading_deg: float = 0.0
    drift_mps: float = 0.0
    drift_to_deg: float = 0.0
    size_m: tuple | None = None
    colour: str | tuple = ""
    poses: tuple = ("floating",)
    pose_period_s: float = 20.0
    outline_m: np.ndarray | None = None
    delta_t_k: float | None = None
    name: str = ""

    def foot_ne(self, time_s: float) -> tuple[float, float]:
        drift = math.radians(self.drift_to_deg)
        return (self.north_m + self.drift_mps * time_s * math.cos(drift),
                self.east_m + self.drift_mps * time_s * math.sin(drift))

    def pose(self, time_s: float) -> str:
        return self.poses[int(time_s // self.pose_period_s) % len(self.poses)]


@dataclass(frozen=True)
class SeaScene:
    """Everything a render needs. ``kind`` "visible" (8-bit RGB) or "thermal" (16-bit raw)."""

    name: str
    kind: str
    camera: CameraSpec
    sensor: SensorModel
    lat_deg: float
    lon_deg: float
    start_time: datetime
    frames: int
    frame_rate_hz: float
    path: Track | PoseTable
    sea: SeaState = SeaState()
    sun_elevation_deg: float = 30.0
    sun_azimuth_deg: float = 180.0
    sky: Sky = Sky()
    haze: Haze = Haze()
    objects: tuple = ()
    refraction: float = DEFAULT_REFRACTION
    description: str = ""
    source: str = "<scene>"
    seed: int = 0
    frame_offset: int = 0
    ffc_interval_s: float = 90.0
    netd_k: float = 0.05
    counts_per_k: float = 60.0
    fixed_pattern_k: float = 0.6
    frame: LocalFrame = field(init=False, repr=False)

    def __post_init__(self):
        object.__setattr__(self, "frame", LocalFrame(self.lat_deg, self.lon_deg, 0.0))

    @property
    def radius_m(self) -> float:
        return local_radius_m(self.lat_deg)

    def frame_time_s(self, index: int) -> float:
        if isinstance(self.path, PoseTable):
            return float(self.path.time_s[index])
        return (index + self.frame_offset) / self.frame_rate_hz

    def camera_at(self, time_s: float, index: int | None = None) -> Camera:
        """The posed camera at a time (a pose table: its row ``index``)."""
        if isinstance(self.path, PoseTable):
            i = int(index if index is not None else np.searchsorted(self.path.time_s, time_s))
            return Camera(self.camera, self.path.ned_from_camera[i], self.path.position_ned[i], self.frame,
                          self.refraction)
        track = self.path
        position, heading = _track_position(track, time_s, self.radius_m)
        roll, pitch, yaw_offset = track.camera_attitude_deg
        base = camera_attitude(math.degrees(heading) + yaw_offset, pitch, roll)
        return Camera(self.camera, base * self._perturbation(time_s), position, self.frame, self.refraction)

    def _perturbation(self, time_s: float) -> Rotation:
        """Attitude noise and vibration as a rotation in camera axes (x: pitch, y: yaw, z: roll)."""
        track = self.path
        angles = np.zeros(3)
        axis_index = {"pitch": 0, "yaw": 1, "roll": 2}
        noise = np.radians(np.asarray(track.attitude_noise_deg, float))
        if noise.any():
            freqs, phases = _noise_terms(self.seed)
            # five sinusoids per axis; the sum has the asked std
            for j, axis in enumerate(("roll", "pitch", "yaw")):  # the order of attitude_noise_deg
                terms = np.sin(2 * math.pi * freqs[j] * time_s + phases[j])
                angles[axis_index[axis]] += noise[j] * math.sqrt(2.0 / len(terms)) * terms.sum()
        for v in track.vibration:
            angles[axis_index[v.axis]] += v.amplitude_rad * math.sin(2 * math.pi * v.frequency_hz * time_s + v.phase_rad)
        return Rotation.from_rotvec(angles)


def _noise_terms(seed: int):
    rng = np.random.default_rng([seed, 7919])
    return rng.uniform(0.05, 0.6, (3, 5)), rng.uniform(0, 2 * math.pi, (3, 5))


def _track_position(track: Track, time_s: float, radius_m: float) -> tuple[np.ndarray, float]:
    """Position (3,) NED and heading (rad) on a straight or turning track."""
    h0 = math.radians(track.heading_deg)
    rate = math.radians(track.turn_rate_deg_s)
    distance = track.speed_mps * time_s
    if abs(rate) < 1e-12:
        north = track.start_north_m + distance * math.cos(h0)
        east = track.start_east_m + distance * math.sin(h0)
        heading = h0
    else:
        heading = h0 + rate * time_s
        r = track.speed_mps / rate
        north = track.start_north_m + r * (math.sin(heading) - math.sin(h0))
        east = track.start_east_m + r * (math.cos(h0) - math.cos(heading))
    altitude = track.altitude_m + track.climb_mps * time_s
    return sea_point_ned(north, east, altitude, radius_m), heading


def sea_point_ned(north_m, east_m, height_m, radius_m: float) -> np.ndarray:
    """The point ``height_m`` above the sea at ground offsets north/east of the origin."""
    distance = math.hypot(north_m, east_m)
    return sphere_point_ned(distance, math.atan2(east_m, north_m), height_m, radius_m)


# ----------------------------------------------------------------------------- the objects' parts
def _rect(length, width, centre=(0.0, 0.0)):
    l, w = length / 2.0, width / 2.0
    return np.array([[l, -w], [l, w], [-l, w], [-l, -w]]) + np.asarray(centre)


def _ellipse(length, width, centre=(0.0, 0.0), n=24):
    a = np.linspace(0, 2 * math.pi, n, endpoint=False)
    return np.column_stack([length / 2 * np.cos(a), width / 2 * np.sin(a)]) + np.asarray(centre)


def _class_parts(obj: SceneObject, time_s: float) -> list[Part]:
    """The parts in the object's own axes (x forward along the heading, y to starboard)."""
    size = obj.size_m
    if obj.cls == "boat":
        # 26 ft (7.92 m), 2.5 m beam (thesis 5.2.6): hull with a pointed bow, cabin, outboard
        length, beam, height = size or (7.92, 2.5, 1.2)
        hull = np.array([[length / 2, 0], [length / 4, beam / 2], [-length / 2, beam / 2 * 0.9],
                         [-length / 2, -beam / 2 * 0.9], [length / 4, -beam / 2]])
        return [Part("hull", "prism", hull, 0.6 * height, COLOURS["white"], 2.0),
                Part("cabin", "prism", _rect(0.25 * length, 0.6 * beam, (0.05 * length, 0)), height,
                     COLOURS["grey"], 4.0),
                Part("engine", "prism", _rect(0.08 * length, 0.25 * beam, (-length / 2 - 0.04 * length, 0)),
                     0.75 * height, COLOURS["black"], 25.0)]
    if obj.cls == "pallet":
        length, width, height = size or (1.2, 0.8, 0.14)  # EUR pallet, 144 mm high, floats
        return [Part("deck", "prism", _rect(length, width), height * 0.4, COLOURS["wood"], 3.0)]
    if obj.cls == "buoy":
        diameter = (size or (0.6,))[0]
        colour = obj.colour if isinstance(obj.colour, tuple) else COLOURS.get(obj.colour or "red")
        return [Part("buoy", "sphere", np.zeros((1, 2)), diameter * 0.25, colour, 1.5, diameter / 2.0)]
    if obj.cls == "person":
        suit = COLOURS["orange"]
        pose = obj.pose(time_s)
        if pose == "floating":  # on the back, long (thesis 6.1)
            return [Part("body", "prism", _ellipse(1.6, 0.5, (-0.15, 0)), 0.18, suit, 5.0),
                    Part("head", "sphere", np.array([[0.8, 0.0]]), 0.08, (0.6, 0.45, 0.35), 15.0, 0.11)]
        if pose == "swimming":
            return [Part("body", "prism", _ellipse(1.0, 0.55, (-0.2, 0)), 0.1, suit, 4.0),
                    Part("head", "sphere", np.array([[0.4, 0.0]]), 0.1, (0.6, 0.45, 0.35), 15.0, 0.11)]
        # upright: only head and shoulders out, down to 20 cm across (thesis 5.2.6, 6.1)
        return [Part("shoulders", "prism", _ellipse(0.3, 0.5), 0.12, suit, 5.0),
                Part("head", "sphere", np.zeros((1, 2)), 0.2, (0.6, 0.45, 0.35), 15.0, 0.11)]
    colour = obj.colour if isinstance(obj.colour, tuple) else COLOURS.get(obj.colour or ("ice" if obj.cls == "ice"
                                                                                          else "grey"))
    height = (size or (0, 0, 0.3 if obj.cls == "ice" else 0.5))[2]
    delta = obj.delta_t_k if obj.delta_t_k is not None else (-3.0 if obj.cls == "ice" else 3.0)
    outline = np.asarray(obj.outline_m, float)
    if obj.cls != "ice":
        return [Part(obj.cls, "prism", outline, height, colour, delta)]
    # a floe: its wet, darker rim (awash, melting) around the dry top, 0.6 m in from the edge
    import shapely

    dry = shapely.Polygon(outline).buffer(-0.6, join_style="mitre")
    parts = [Part("wet edge", "prism", outline, height, tuple(0.55 * c for c in colour), delta + 1.5)]
    if isinstance(dry, shapely.Polygon) and not dry.is_empty:
        parts.append(Part("ice", "prism", np.asarray(dry.exterior.coords)[:-1], height * 1.01, colour, delta))
    return parts


def object_parts(obj: SceneObject, time_s: float) -> list[Part]:
    """The object's parts at a time, offsets turned to north/east by its heading."""
    heading = math.radians(obj.heading_deg)
    c, s = math.cos(heading), math.sin(heading)
    turn = np.array([[c, s], [-s, c]])  # (x fwd, y stbd) row vectors -> (north, east)
    parts = _class_parts(obj, time_s)
    if obj.cls in ("ice", "polygon"):
        return parts  # outlines given in north/east already
    return [Part(p.name, p.kind, p.outline_m @ turn, p.height_m, p.rgb, p.delta_t_k, p.radius_m) for p in parts]


# ----------------------------------------------------------------------------- reading TOML
class _Fields:
    """A TOML table read field by field; errors name ``prefix.key`` and the file."""

    def __init__(self, table, prefix: str, source: str):
        if not isinstance(table, dict):
            raise BadInputError(prefix.rstrip("."), "must be a table", source)
        self.table, self.prefix, self.source, self.used = table, prefix, source, set()

    def bad(self, key, problem):
        return BadInputError(f"{self.prefix}{key}", problem, self.source)

    def has(self, key):
        return key in self.table

    def number(self, key, default=None, low=-math.inf, high=math.inf, positive=False, required=False):
        self.used.add(key)
        if key not in self.table:
            if required:
                raise self.bad(key, "missing")
            return default
        value = self.table[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise self.bad(key, f"must be a finite number, got {value!r}")
        if positive and value <= 0:
            raise self.bad(key, f"must be > 0, got {value!r}")
        if not low <= value <= high:
            raise self.bad(key, f"must be in [{low:g}, {high:g}], got {value!r}")
        return float(value)

    def integer(self, key, default=None, low=0, high=10**9):
        value = self.number(key, default, low, high)
        if value is not None and int(value) != value:
            raise self.bad(key, f"must be an integer, got {self.table[key]!r}")
        return None if value is None else int(value)

    def text(self, key, default=None, choices=None):
        self.used.add(key)
        if key not in self.table:
            return default
        value = self.table[key]
        if not isinstance(value, str):
            raise self.bad(key, f"must be a string, got {value!r}")
        if choices is not None and value not in choices:
            raise self.bad(key, f"must be one of {', '.join(choices)}, got {value!r}")
        return value

    def numbers(self, key, count, default=None):
        self.used.add(key)
        if key not in self.table:
            return default
        value = self.table[key]
        if not isinstance(value, list) or len(value) != count or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value):
            raise self.bad(key, f"must be a list of {count} numbers, got {value!r}")
        return tuple(float(v) for v in value)

    def polygon(self, key):
        self.used.add(key)
        value = self.table.get(key)
        try:
            array = np.asarray(value, float)
        except (TypeError, ValueError):
            raise self.bad(key, "must be a list of [north_m, east_m] pairs") from None
        if array.ndim != 2 or array.shape[1] != 2 or len(array) < 3 or not np.isfinite(array).all():
            raise self.bad(key, "must be a list of at least 3 [north_m, east_m] pairs")
        import shapely

        polygon = shapely.Polygon(array)
        if not polygon.is_valid or polygon.area <= 0:
            raise self.bad(key, "must be a simple polygon with an area (no self-crossing)")
        return array

    def table_of(self, key):
        self.used.add(key)
        return _Fields(self.table.get(key, {}), f"{self.prefix}{key}.", self.source)

    def list_of(self, key):
        self.used.add(key)
        value = self.table.get(key, [])
        if not isinstance(value, list):
            raise self.bad(key, "must be an array of tables ([[...]])")
        return [_Fields(item, f"{self.prefix}{key}[{i}].", self.source) for i, item in enumerate(value)]

    def done(self):
        unknown = sorted(set(self.table) - self.used)
        if unknown:
            raise self.bad(unknown[0], "unknown field")


def _colour(fields: _Fields, key: str, default):
    if not fields.has(key):
        return default
    value = fields.table[key]
    fields.used.add(key)
    if isinstance(value, str):
        if value not in COLOURS:
            raise fields.bad(key, f"must be one of {', '.join(COLOURS)} or [r, g, b], got {value!r}")
        return value
    rgb = fields.numbers(key, 3)
    if not all(0 <= v <= 1 for v in rgb):
        raise fields.bad(key, f"must be in [0, 1], got {list(rgb)}")
    return rgb


def _parse_camera(fields: _Fields, base: Path | None, kind_default: str):
    name = fields.text("name")
    file = fields.text("file")
    if (name is None) == (file is None):
        raise fields.bad("name", "give exactly one of name (a built-in camera) or file (a camera TOML)")
    try:
        if file is not None:
            path = Path(file)
            if not path.is_absolute() and base is not None:
                path = base / path
            spec = load_camera(path)
        else:
            spec = load_camera(name)
    except BadInputError as error:
        raise fields.bad("file" if file else "name", error.problem) from None
    kind = fields.text("render", kind_default, ("visible", "thermal"))
    bit_depth = 16 if kind == "thermal" else 8
    sensor = SensorModel(
        noise_std=fields.number("read_noise", 1.0, 0.0, 255.0),
        blur_sigma_px=fields.number("blur_sigma_px", 0.6, 0.0, 50.0),
        bit_depth=bit_depth,
        full_well_e=fields.number("full_well_e", 12000.0 if kind == "visible" else 0.0, 0.0, 1e9),
        exposure_s=fields.number("exposure_ms", 10.0, 0.0, 10000.0) / 1000.0,
        rolling_shutter_s=fields.number("rolling_shutter_ms", 0.0, 0.0, 1000.0) / 1000.0,
    )
    thermal = {"netd_k": fields.number("netd_mk", 50.0, 0.0, 5000.0) / 1000.0,
               "counts_per_k": fields.number("counts_per_k", 60.0, 0.01, 10000.0, positive=True),
               "ffc_interval_s": fields.number("ffc_interval_s", 90.0, 0.0, 1e6),
               "fixed_pattern_k": fields.number("fixed_pattern_k", 0.6, 0.0, 50.0)}
    return spec, kind, sensor, thermal


def _angle_amplitude(fields: _Fields, spec: CameraSpec) -> float:
    given = [k for k in ("amplitude_deg", "amplitude_px", "amplitude_um") if fields.has(k)]
    if len(given) != 1:
        raise fields.bad("amplitude_um", "give exactly one of amplitude_deg, amplitude_px, amplitude_um")
    key = given[0]
    value = fields.number(key, low=0.0, high=1e6)
    if key == "amplitude_deg":
        return math.radians(value)
    pixels = value
    if key == "amplitude_um":
        if not spec.pixel_pitch_um:
            raise fields.bad(key, f"the camera {spec.name!r} has no pixel_pitch_um; give amplitude_px")
        pixels = value / spec.pixel_pitch_um
    # the focal-plane displacement of a rotation at the image centre: f tan(angle)
    return math.atan(pixels / spec.intrinsics.fy)


def _parse_path(fields: _Fields, spec: CameraSpec, frame: LocalFrame, base: Path | None, radius_m: float):
    kind = fields.text("kind", "track", ("track", "poses"))
    if kind == "poses":
        file = fields.text("file")
        if file is None:
            raise fields.bad("file", "missing (the pose table CSV)")
        path = Path(file) if Path(file).is_absolute() or base is None else base / file
        rows = read_csv_rows(path, ["time_s", "lat_deg", "lon_deg", "alt_m", "roll_deg", "pitch_deg", "yaw_deg"])
        if not rows:
            raise fields.bad("file", "the pose table has no rows")
        times = np.array([r["time_s"] for r in rows])
        ned = frame.geodetic_to_ned(np.array([r["lat_deg"] for r in rows]), np.array([r["lon_deg"] for r in rows]),
                                    np.zeros(len(rows))).reshape(-1, 3)
        positions = np.array([sea_point_ned(n, e, r["alt_m"], radius_m) for (n, e, _), r in zip(ned, rows)])
        attitudes = Rotation.concatenate([camera_attitude(r["yaw_deg"], r["pitch_deg"], r["roll_deg"]) for r in rows])
        fields.done()
        return PoseTable(times, positions, attitudes)
    vibrations = []
    for v in fields.list_of("vibration"):
        axis = v.text("axis", None, ("roll", "pitch", "yaw"))
        if axis is None:
            raise v.bad("axis", "missing (roll, pitch or yaw)")
        amplitude = _angle_amplitude(v, spec)
        vibrations.append(Vibration(axis, amplitude, v.number("frequency_hz", 50.0, 0.0, 10000.0),
                                    math.radians(v.number("phase_deg", 0.0))))
        v.done()
    track = Track(
        start_north_m=fields.number("start_north_m", 0.0, -1e6, 1e6),
        start_east_m=fields.number("start_east_m", 0.0, -1e6, 1e6),
        altitude_m=fields.number("altitude_m", 100.0, 0.0, 50000.0, positive=True),
        climb_mps=fields.number("climb_mps", 0.0, -100.0, 100.0),
        speed_mps=fields.number("speed_mps", 0.0, 0.0, 1000.0),
        heading_deg=fields.number("heading_deg", 0.0, -360.0, 360.0),
        turn_rate_deg_s=fields.number("turn_rate_deg_s", 0.0, -90.0, 90.0),
        camera_attitude_deg=fields.numbers("camera_attitude_deg", 3, (0.0, -90.0, 0.0)),
        attitude_noise_deg=fields.numbers("attitude_noise_deg", 3, (0.0, 0.0, 0.0)),
        vibration=tuple(vibrations),
    )
    if not -90.0 <= track.camera_attitude_deg[1] <= 90.0:
        raise fields.bad("camera_attitude_deg", f"pitch must be in [-90, 90], got {track.camera_attitude_deg[1]}")
    if any(n < 0 or n > 20 for n in track.attitude_noise_deg):
        raise fields.bad("attitude_noise_deg", "must be in [0, 20] deg")
    fields.done()
    return track


def _parse_object(f: _Fields) -> list[SceneObject]:
    cls = f.text("class")
    if cls is None:
        raise f.bad("class", f"missing (one of {', '.join(OBJECT_CLASSES)})")
    if cls not in OBJECT_CLASSES:
        raise f.bad("class", f"must be one of {', '.join(OBJECT_CLASSES)}, got {cls!r}")
    size = None
    if any(f.has(k) for k in ("length_m", "width_m", "height_m", "diameter_m")):
        if cls == "buoy":
            size = (f.number("diameter_m", 0.6, 0.0, 100.0, positive=True),)
        else:
            defaults = {"boat": (7.92, 2.5, 1.2), "pallet": (1.2, 0.8, 0.14)}.get(cls, (0.0, 0.0, 0.3))
            size = (f.number("length_m", defaults[0], 0.0, 1000.0, positive=cls in ("boat", "pallet")),
                    f.number("width_m", defaults[1], 0.0, 1000.0, positive=cls in ("boat", "pallet")),
                    f.number("height_m", defaults[2], 0.0, 100.0))
    poses = ("floating",)
    if f.has("pose") or f.has("poses"):
        if cls != "person":
            raise f.bad("pose", "only a person has poses")
        if f.has("poses"):
            f.used.add("poses")
            poses = f.table["poses"]
            if not isinstance(poses, list) or not poses or any(p not in PERSON_POSES for p in poses):
                raise f.bad("poses", f"must be a list of {', '.join(PERSON_POSES)}")
            poses = tuple(poses)
        else:
            poses = (f.text("pose", "floating", PERSON_POSES),)
    outline = None
    if cls in ("ice", "polygon"):
        if not f.has("outline_m"):
            raise f.bad("outline_m", "missing (a list of [north_m, east_m] vertices)")
        outline = f.polygon("outline_m")
    north = f.number("north_m", None, -1e6, 1e6)
    east = f.number("east_m", None, -1e6, 1e6)
    if outline is not None:
        north, east = north or 0.0, east or 0.0
        outline = outline - [0.0, 0.0]
    elif north is None or east is None:
        raise f.bad("north_m" if north is None else "east_m", "missing (the object's position)")
    obj = SceneObject(
        cls=cls, north_m=north, east_m=east,
        heading_deg=f.number("heading_deg", 0.0, -360.0, 360.0),
        drift_mps=f.number("drift_mps", 0.0, 0.0, 50.0),
        drift_to_deg=f.number("drift_to_deg", 0.0, -360.0, 360.0),
        size_m=size, colour=_colour(f, "colour", ""), poses=poses,
        pose_period_s=f.number("pose_period_s", 20.0, 0.0, 1e6, positive=True),
        outline_m=outline, delta_t_k=f.number("delta_t_k", None, -100.0, 200.0), name=f.text("name", cls),
    )
    f.done()
    return [obj]


def _ice_field(f: _Fields, seed: int) -> list[SceneObject]:
    """Random floes (irregular convex-ish polygons) over a rectangle, drifting together."""
    count = f.integer("count", 20, 1, 100000)
    centre = f.numbers("centre_m", 2, (0.0, 0.0))
    extent = f.numbers("extent_m", 2, (200.0, 200.0))
    radius = f.numbers("radius_m", 2, (3.0, 15.0))
    if not 0 < radius[0] <= radius[1]:
        raise f.bad("radius_m", "must be [min, max] with 0 < min <= max")
    drift = f.number("drift_mps", 0.0, 0.0, 10.0)
    drift_to = f.number("drift_to_deg", 0.0, -360.0, 360.0)
    f.done()
    rng = np.random.default_rng([seed, 104729])
    floes, placed = [], []
    for i in range(count * 5):
        if len(floes) == count:
            break
        r = rng.uniform(*radius)
        n = centre[0] + rng.uniform(-0.5, 0.5) * extent[0]
        e = centre[1] + rng.uniform(-0.5, 0.5) * extent[1]
        if any(math.hypot(n - pn, e - pe) < (r + pr) * 1.05 for pn, pe, pr in placed):
            continue  # floes do not overlap: gaps of open water between them
        angles = np.sort(rng.uniform(0, 2 * math.pi, 9))
        radii = r * rng.uniform(0.7, 1.0, 9)
        outline = np.column_stack([n + radii * np.cos(angles), e + radii * np.sin(angles)])
        placed.append((n, e, r))
        floes.append(SceneObject("ice", 0.0, 0.0, drift_mps=drift, drift_to_deg=drift_to, outline_m=outline,
                                 size_m=(0.0, 0.0, 0.3), name=f"floe {len(floes)}"))
    return floes


def parse_scene(text: str, source: str = "<scene>", base: Path | None = None) -> SeaScene:
    """Parse and validate a scene's TOML text; errors name the field and ``source``."""
    try:
        table = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise BadInputError("scene file", f"not valid TOML ({error})", source) from None
    f = _Fields(table, "", source)
    name = f.text("name", Path(source).stem)
    lat = f.number("lat_deg", 63.44, -89.0, 89.0)
    lon = f.number("lon_deg", 10.4, -180.0, 360.0)
    when_text = f.text("start_time", "2017-06-15T12:00:00Z")
    try:
        when = datetime.fromisoformat(when_text.replace("Z", "+00:00"))
    except ValueError:
        raise f.bad("start_time", f"must be an ISO 8601 time like 2017-06-15T12:00:00Z, got {when_text!r}") from None
    if when.tzinfo is None:
        when = when.replace(tzinfo=timezone.utc)
    spec, kind, sensor, thermal = _parse_camera(f.table_of("camera"), base, "visible")
    frame = LocalFrame(lat, lon, 0.0)
    radius = local_radius_m(lat)
    path = _parse_path(f.table_of("path"), spec, frame, base, radius)
    sea_f = f.table_of("sea")
    fetch = sea_f.number("fetch_km", None, 0.1, 5000.0)
    sea = SeaState(wind_speed_mps=sea_f.number("wind_speed_mps", 5.0, 0.5, 40.0),
                   wind_from_deg=sea_f.number("wind_from_deg", 270.0, -360.0, 360.0),
                   fetch_m=None if fetch is None else fetch * 1000.0,
                   significant_wave_height_m=sea_f.number("significant_wave_height_m", None, 0.0, 20.0),
                   temperature_c=sea_f.number("temperature_c", 8.0, -2.5, 40.0),
                   whitecaps=bool(sea_f.table.get("whitecaps", True)))
    sea_f.used.add("whitecaps")
    sea_f.done()
    sun_f = f.table_of("sun")
    if sun_f.has("elevation_deg") or sun_f.has("azimuth_deg"):
        elevation = sun_f.number("elevation_deg", 30.0, -90.0, 90.0)
        azimuth = sun_f.number("azimuth_deg", 180.0, -360.0, 360.0)
    else:
        elevation, azimuth = sun_position_deg(when, lat, lon)
    sun_f.done()
    sky_f = f.table_of("sky")
    sky = Sky(zenith_rgb=_colour(sky_f, "zenith_rgb", Sky.zenith_rgb),
              horizon_rgb=_colour(sky_f, "horizon_rgb", Sky.horizon_rgb),
              cloud_fraction=sky_f.number("cloud_fraction", Sky.cloud_fraction, 0.0, 1.0),
              cloud_cell_m=sky_f.number("cloud_cell_m", Sky.cloud_cell_m, 0.0, 1e5, positive=True),
              clear_sky_temperature_c=sky_f.number("clear_sky_temperature_c", Sky.clear_sky_temperature_c, -100, 40),
              cloud_temperature_c=sky_f.number("cloud_temperature_c", Sky.cloud_temperature_c, -100, 40),
              cloud_height_m=sky_f.number("cloud_height_m", Sky.cloud_height_m, 0, 20000, positive=True),
              air_temperature_c=sky_f.number("air_temperature_c", None, -60, 50),
              lwir_extinction_per_km=sky_f.number("lwir_extinction_per_km", Sky.lwir_extinction_per_km, 0.0, 10.0))
    sky_f.done()
    haze_f = f.table_of("haze")
    haze = Haze(visibility_km=haze_f.number("visibility_km", 30.0, 0.05, 1000.0, positive=True),
                rgb=_colour(haze_f, "rgb", Haze.rgb))
    haze_f.done()
    seed = f.integer("seed", 0, 0, 2**63)
    objects = []
    for item in f.list_of("objects"):
        objects += _parse_object(item)
    for item in f.list_of("ice_field"):
        objects += _ice_field(item, seed + len(objects))
    frames = f.integer("frames", 100, 1, 10**7)
    rate = f.number("frame_rate_hz", 25.0, 0.001, 10000.0, positive=True)
    if isinstance(path, PoseTable):
        frames = len(path.time_s)
    scene = SeaScene(name=name, kind=kind, camera=spec, sensor=sensor, lat_deg=lat, lon_deg=lon, start_time=when,
                     frames=frames, frame_rate_hz=rate, path=path, sea=sea, sun_elevation_deg=elevation,
                     sun_azimuth_deg=azimuth, sky=sky, haze=haze, objects=tuple(objects),
                     refraction=f.number("refraction", DEFAULT_REFRACTION, -1.0, 0.99),
                     description=f.text("description", ""), source=source, seed=seed,
                     frame_offset=f.integer("frame_offset", 0, 0, 10**9), **thermal)
    f.done()
    check_sees_sea(scene)
    return scene


def check_sees_sea(scene: SeaScene) -> None:
    """BadInputError if the camera of frame 0 sees no sea at all (it looks only at the sky)."""
    camera = scene.camera_at(scene.frame_time_s(0), 0)
    k = camera.intrinsics
    uu, vv = np.meshgrid(np.linspace(0, k.width - 1, 17), np.linspace(0, k.height - 1, 17))
    hits = camera.back_project_sea(np.column_stack([uu.ravel(), vv.ravel()]))
    if not np.isfinite(hits[:, 0]).any():
        yaw, pitch, roll = camera.attitude_deg
        raise BadInputError("path.camera_attitude_deg", f"the camera sees no sea in frame 0 (pitch {pitch:.1f} deg, "
                            f"altitude {camera.altitude_m:.0f} m): the whole image is sky", scene.source)


# ----------------------------------------------------------------------------- the built-in scenes
def scene_names() -> list[str]:
    """Names of the built-in scenes (TOML files shipped in seacam/sim/scenes)."""
    folder = resources.files("seacam.sim") / "scenes"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml") and not p.name.startswith("_"))


def load_scene(name_or_path: str | Path) -> SeaScene:
    """A built-in scene by name, or a scene TOML file by path."""
    text_name = str(name_or_path)
    if text_name in scene_names():
        folder = resources.files("seacam.sim") / "scenes"
        resource = folder / f"{text_name}.toml"
        return parse_scene(resource.read_text(), source=f"built-in:{text_name}", base=Path(str(folder)))
    path = Path(text_name)
    if not path.is_file():
        raise BadInputError("SCENE", f"no built-in scene or file named {text_name!r} "
                            f"(built-in: {', '.join(scene_names())})")
    return parse_scene(path.read_text(), source=str(path), base=path.parent)
