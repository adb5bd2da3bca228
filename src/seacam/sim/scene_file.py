"""Scenes read from TOML (the format of docs/sim.md) and the built-in scenes; every error
names the file's field, e.g. ``objects[2].length_m: must be > 0``."""

from __future__ import annotations

import math
import tomllib
from datetime import datetime, timezone
from importlib import resources
from pathlib import Path

import numpy as np
import shapely
from scipy.spatial.transform import Rotation

from seacam.errors import BadInputError
from seacam.geometry import (
    CameraSpec,
    LocalFrame,
    camera_attitude,
    load_camera,
)
from seacam.geometry.earth import DEFAULT_REFRACTION, local_radius_m
from seacam.io import read_csv_rows
from seacam.sim.coast import land_view, read_terrain_dsm, terrain_shading
from seacam.sim.ice import MAX_COVERAGE, MAX_PIECES, brash_pieces
from seacam.sim.scene import (
    COLOURS,
    OBJECT_CLASSES,
    PERSON_POSES,
    TERRAIN_COLOURS,
    Haze,
    PoseTable,
    SceneObject,
    SeaScene,
    SeaState,
    Sky,
    Terrain,
    Track,
    Vibration,
    sea_point_ned,
)
from seacam.sim.sensor import SensorModel
from seacam.sim.sun import sun_position_deg
from seacam.sim.video import CODECS, Compression

__all__ = ["parse_scene", "load_scene", "scene_names", "check_sees_sea"]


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
    settings = {"netd_k": fields.number("netd_mk", 50.0, 0.0, 5000.0) / 1000.0,
               "counts_per_k": fields.number("counts_per_k", 60.0, 0.01, 10000.0, positive=True),
               "ffc_interval_s": fields.number("ffc_interval_s", 90.0, 0.0, 1e6),
               "fixed_pattern_k": fields.number("fixed_pattern_k", 0.6, 0.0, 50.0)}
    if fields.has("compression"):
        c = fields.table_of("compression")
        settings["compression"] = Compression(c.text("codec", "mjpeg", CODECS), c.integer("quality", 75, 1, 100))
        c.done()
    return spec, kind, sensor, settings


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


def _parse_object(f: _Fields, seed) -> list[SceneObject]:
    cls = f.text("class")
    if cls is None:
        raise f.bad("class", f"missing (one of {', '.join(OBJECT_CLASSES)})")
    if cls not in OBJECT_CLASSES:
        raise f.bad("class", f"must be one of {', '.join(OBJECT_CLASSES)}, got {cls!r}")
    if cls == "brash":
        return _brash_field(f, seed)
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
    if cls != "ice" and f.has("melt_pond_fraction"):
        raise f.bad("melt_pond_fraction", "only ice floes have melt ponds")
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
        melt_pond_fraction=f.number("melt_pond_fraction", 0.0, 0.0, 0.8),
    )
    f.done()
    return [obj]


def _brash_field(f: _Fields, seed) -> list[SceneObject]:
    """``class = "brash"``: a field of small pieces in a polygon (seacam.sim.ice)."""
    if not f.has("outline_m"):
        raise f.bad("outline_m", "missing (the field's polygon: a list of [north_m, east_m] vertices)")
    outline = f.polygon("outline_m")
    coverage = f.number("coverage", 0.3, 0.0, MAX_COVERAGE, positive=True)
    size = f.numbers("piece_size_m", 2, (0.3, 2.0))
    if not 0.05 <= size[0] <= size[1] <= 20.0:
        raise f.bad("piece_size_m", f"must be [smallest, largest] with 0.05 <= smallest <= largest <= 20, got "
                                    f"{list(size)}")
    alpha = f.number("size_exponent", 2.0, 0.0, 5.0)
    height = f.number("height_m", 0.1, 0.0, 5.0)
    drift = f.number("drift_mps", 0.0, 0.0, 10.0)
    drift_to = f.number("drift_to_deg", 0.0, -360.0, 360.0)
    name = f.text("name", "brash")
    f.done()
    field_area = shapely.Polygon(outline).area
    if coverage * field_area / (0.4 * size[0] ** 2) > MAX_PIECES:
        raise f.bad("coverage", f"would need more than {MAX_PIECES} pieces of {size[0]:g} m in a field of "
                                f"{field_area:.0f} m^2: a smaller field or larger pieces")
    pieces = brash_pieces(outline, coverage, size, alpha, height, seed, drift, drift_to, name)
    reached = sum(shapely.Polygon(p.outline_m).area for p in pieces) / field_area
    if reached < 0.95 * coverage:
        raise f.bad("coverage", f"the pieces jam at {reached:.2f} of the field, short of {coverage:g}: ask for less "
                                "or a wider piece_size_m")
    return pieces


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
    ponds = f.number("melt_pond_fraction", 0.0, 0.0, 0.8)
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
                                 size_m=(0.0, 0.0, 0.3), name=f"floe {len(floes)}", melt_pond_fraction=ponds))
    return floes


def _parse_terrain(f: _Fields, base: Path | None, source: str, sea: SeaState, sun_elevation_deg: float,
                   sun_azimuth_deg: float, seed: int) -> Terrain:
    """``[terrain]``: a coast's DSM, the land's colour and temperature."""
    value = f.text("dsm")
    if value is None:
        raise f.bad("dsm", "missing (a DSM file: GeoTIFF or SRTM .hgt, beside the scene or in the data folder's dem/)")
    dsm = read_terrain_dsm(value, base, source)
    colour = f.table.get("colour", "rock")
    f.used.add("colour")
    if isinstance(colour, str):
        if colour not in TERRAIN_COLOURS:
            raise f.bad("colour", f"must be one of {', '.join(TERRAIN_COLOURS)} or [r, g, b], got {colour!r}")
        rgb = TERRAIN_COLOURS[colour]
    else:
        rgb = f.numbers("colour", 3)
        if not all(0 <= v <= 1 for v in rgb):
            raise f.bad("colour", f"must be in [0, 1], got {list(rgb)}")
    temperature = f.number("temperature_c", sea.temperature_c + 4.0, -60.0, 80.0)
    f.done()
    return Terrain(dsm, rgb, temperature, terrain_shading(dsm, sun_elevation_deg, sun_azimuth_deg, seed))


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
    spec, kind, sensor, settings = _parse_camera(f.table_of("camera"), base, "visible")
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
              lwir_extinction_per_km=sky_f.number("lwir_extinction_per_km", None, 0.0, 10.0))
    sky_f.done()
    haze_f = f.table_of("haze")
    haze = Haze(visibility_km=haze_f.number("visibility_km", 30.0, 0.05, 1000.0, positive=True),
                rgb=_colour(haze_f, "rgb", Haze.rgb),
                relative_humidity=haze_f.number("relative_humidity", Haze.relative_humidity, 0.0, 1.0),
                vapour_scale_height_km=haze_f.number("vapour_scale_height_km", Haze.vapour_scale_height_km, 0.0, 20.0,
                                                     positive=True),
                lapse_rate_k_per_km=haze_f.number("lapse_rate_k_per_km", Haze.lapse_rate_k_per_km, 0.0, 9.8))
    haze_f.done()
    seed = f.integer("seed", 0, 0, 2**63)
    terrain = None
    if f.has("terrain"):
        terrain = _parse_terrain(f.table_of("terrain"), base, source, sea, elevation, azimuth, seed)
    objects = []
    for i, item in enumerate(f.list_of("objects")):
        objects += _parse_object(item, [seed, 7727, i])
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
                     frame_offset=f.integer("frame_offset", 0, 0, 10**9), terrain=terrain, **settings)
    f.done()
    check_sees_sea(scene)
    return scene


def check_sees_sea(scene: SeaScene) -> None:
    """BadInputError naming the scene and its camera if the camera of frame 0 sees no sea
    at all: it looks only at the sky, or (with a coast) only at land and sky."""
    camera = scene.camera_at(scene.frame_time_s(0), 0)
    k = camera.intrinsics
    if scene.terrain is None:
        uu, vv = np.meshgrid(np.linspace(0, k.width - 1, 17), np.linspace(0, k.height - 1, 17))
        sea = np.isfinite(camera.back_project_sea(np.column_stack([uu.ravel(), vv.ravel()]))[:, 0])
        what = "the whole image is sky"
    else:
        land = land_view(scene.terrain, camera).mask
        uu, vv = np.meshgrid(np.arange(k.width, dtype=float), np.arange(k.height, dtype=float))
        sea = np.isfinite(camera.back_project_sea(np.column_stack([uu.ravel(), vv.ravel()]))[:, 0]) & ~land.ravel()
        what = f"the image is {100.0 * land.mean():.0f} % land and the rest sky"
    if not sea.any():
        yaw, pitch, roll = camera.attitude_deg
        raise BadInputError("path.camera_attitude_deg", f"the camera sees no sea in frame 0 of scene {scene.name!r} "
                            f"(camera {scene.camera.source}, pitch {pitch:.1f} deg, altitude {camera.altitude_m:.0f} "
                            f"m): {what}", scene.source)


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
