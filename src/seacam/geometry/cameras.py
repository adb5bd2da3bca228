"""The camera database (the thesis's cameras) and user camera files (TOML).

Keys (DESIGN.md): ``name``, ``width_px``, ``height_px``, and either the data sheet
(``pixel_pitch_um`` + ``focal_length_mm``, or the angles of view ``hfov_deg`` +
``vfov_deg``) or calibrated ``fx_px``, ``fy_px`` (with optional ``cx_px``, ``cy_px``,
``skew``); distortion ``k1``, ``k2``, ``p1``, ``p2``, ``k3`` (OpenCV's order). Calibrated
values win over the angles of view, which win over pitch and focal length.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from seacam.errors import BadInputError
from seacam.geometry.intrinsics import Distortion, Intrinsics
from seacam.geometry.projection import field_r2

__all__ = ["CameraSpec", "check_lens", "load_camera", "camera_names", "parse_camera"]

_KNOWN_KEYS = {
    "name": str,
    "width_px": int,
    "height_px": int,
    "pixel_pitch_um": float,
    "focal_length_mm": float,
    "hfov_deg": float,
    "vfov_deg": float,
    "fx_px": float,
    "fy_px": float,
    "cx_px": float,
    "cy_px": float,
    "skew": float,
    "k1": float,
    "k2": float,
    "p1": float,
    "p2": float,
    "k3": float,
}


@dataclass(frozen=True)
class CameraSpec:
    """A camera without a pose: its name, intrinsics and lens distortion."""

    name: str
    intrinsics: Intrinsics
    distortion: Distortion
    source: str
    focal_length_mm: float | None = None
    pixel_pitch_um: float | None = None

    def __post_init__(self):
        check_lens(self.intrinsics, self.distortion, self.source)


def check_lens(intrinsics: Intrinsics, distortion: Distortion, where: str | None = None) -> None:
    """Refuse a lens whose radial polynomial folds back inside the image: past its fold
    no ray reaches a pixel, and rays from far outside the field land inside it.

    The image's corners, in distorted normalised coordinates, must lie within the largest
    radius the polynomial reaches before it folds (tangential terms aside).
    """
    if math.isinf(distortion.max_radius):
        return
    r = distortion.max_radius
    r2 = r * r
    reach = r * (1.0 + r2 * (distortion.k1 + r2 * (distortion.k2 + r2 * distortion.k3)))
    corner = math.sqrt(field_r2(intrinsics))
    if reach <= corner:
        name = next(key for key in ("k1", "k2", "k3") if getattr(distortion, key) != 0.0)
        raise BadInputError(name, f"the lens folds back inside the image (its polynomial turns at normalised "
                            f"radius {reach:.3g}, the image's corners are at {corner:.3g}); no ray reaches "
                            f"the pixels beyond", where)


def camera_names() -> list[str]:
    """Names of the built-in cameras."""
    folder = resources.files("seacam.geometry") / "cameras"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def load_camera(name_or_path: str | Path) -> CameraSpec:
    """A built-in camera by name, or a camera TOML file by path."""
    text_name = str(name_or_path)
    if text_name in camera_names():
        resource = resources.files("seacam.geometry") / "cameras" / f"{text_name}.toml"
        return parse_camera(resource.read_text(), source=f"built-in:{text_name}")
    path = Path(text_name)
    if not path.is_file():
        raise BadInputError(
            "camera",
            f"no built-in camera or file named {text_name!r} "
            f"(built-in: {', '.join(camera_names())})",
        )
    try:
        text = path.read_text()
    except OSError as error:
        raise BadInputError("camera", f"cannot read {path}: {error.strerror}") from None
    return parse_camera(text, source=str(path))


def _typed(table: dict, key: str, source: str):
    value = table[key]
    kind = _KNOWN_KEYS[key]
    if kind is str:
        if not isinstance(value, str):
            raise BadInputError(key, f"must be a string, got {value!r}", source)
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise BadInputError(key, f"must be a number, got {value!r}", source)
    if kind is int:
        if int(value) != value:
            raise BadInputError(key, f"must be an integer, got {value!r}", source)
        return int(value)
    return float(value)


def parse_camera(text: str, source: str = "<camera>") -> CameraSpec:
    """Parse and validate camera TOML text; errors name the field and ``source``."""
    try:
        table = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise BadInputError("camera file", f"not valid TOML ({error})", source) from None
    unknown = sorted(set(table) - set(_KNOWN_KEYS))
    if unknown:
        raise BadInputError(unknown[0], "unknown key", source)
    for key in ("name", "width_px", "height_px"):
        if key not in table:
            raise BadInputError(key, "missing", source)
    values = {key: _typed(table, key, source) for key in table}

    def make_intrinsics() -> Intrinsics:
        width, height = values["width_px"], values["height_px"]
        if "fx_px" in values or "fy_px" in values:
            for key in ("fx_px", "fy_px"):
                if key not in values:
                    raise BadInputError(key, "missing (calibrated intrinsics need both)", source)
            return Intrinsics(
                fx=values["fx_px"],
                fy=values["fy_px"],
                cx=values.get("cx_px", (width - 1) / 2.0),
                cy=values.get("cy_px", (height - 1) / 2.0),
                width=width,
                height=height,
                skew=values.get("skew", 0.0),
            )
        if "hfov_deg" in values or "vfov_deg" in values:
            for key in ("hfov_deg", "vfov_deg"):
                if key not in values:
                    raise BadInputError(key, "missing (angles of view need both)", source)
                if not 0 < values[key] < 180:
                    raise BadInputError(key, f"must be in (0, 180), got {values[key]}", source)
            return Intrinsics.from_field_of_view(width, height, values["hfov_deg"], values["vfov_deg"])
        for key in ("pixel_pitch_um", "focal_length_mm"):
            if key not in values:
                raise BadInputError(key, "missing (or give fx_px and fy_px)", source)
        return Intrinsics.from_datasheet(
            width, height, values["pixel_pitch_um"], values["focal_length_mm"]
        )

    try:
        intrinsics = make_intrinsics()
        distortion = Distortion(**{k: values.get(k, 0.0) for k in ("k1", "k2", "p1", "p2", "k3")})
    except BadInputError as error:
        if error.where is None:
            raise BadInputError(error.field, error.problem, source) from None
        raise
    return CameraSpec(
        name=values["name"],
        intrinsics=intrinsics,
        distortion=distortion,
        source=source,
        focal_length_mm=values.get("focal_length_mm"),
        pixel_pitch_um=values.get("pixel_pitch_um"),
    )
