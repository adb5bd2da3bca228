"""The attitude part's pictures: a photo with its detected and synthetic skylines (fig.
3.9), an image with its horizon drawn, the skyline elements' profile and map. Each is
written atomically as PNG."""

from __future__ import annotations

import io
import math
from pathlib import Path

import cv2
import numpy as np

from seacam.errors import BadInputError
from seacam.io import atomic_write_bytes

__all__ = ["write_skyline_plot", "draw_horizon", "write_elements_plot"]


def write_skyline_plot(path: Path, image: np.ndarray, detected, synthetic_pixels: np.ndarray,
                       title: str = "", max_width_px: int = 1600) -> Path:
    """The image with its detected skyline (line) and synthetic skyline (red dots), fig. 3.9,
    and below it a full-resolution close-up of the middle of the skyline.

    ``synthetic_pixels`` (M, 2) and the detected skyline are in full-image pixels; the
    overview is scaled to at most ``max_width_px`` wide. Written atomically as PNG.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    grey = image if image.ndim == 2 else image[..., :3].mean(axis=2)
    height, width = grey.shape
    step = max(1, int(math.ceil(width / max_width_px)))
    small = grey[::step, ::step]
    inch_w = small.shape[1] / 100
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(inch_w, small.shape[0] / 100 + inch_w / 3 + 0.6), dpi=100,
                                         gridspec_kw={"height_ratios": [small.shape[0] / small.shape[1], 1 / 3]})

    def draw(axes, extent, marker_size, line_width):
        if detected is not None:
            axes.plot(detected.columns, detected.rows, color="#00e5ff", linewidth=line_width, label="detected skyline")
        if len(synthetic_pixels):
            axes.plot(synthetic_pixels[:, 0], synthetic_pixels[:, 1], "o", color="red", markersize=marker_size,
                      label="synthetic skyline (DSM elements)")
        axes.set_xlim(extent[0], extent[1])
        axes.set_ylim(extent[3], extent[2])
        axes.set_axis_off()

    top.imshow(small, cmap="gray", extent=(-0.5, width - 0.5, height - 0.5, -0.5), interpolation="bilinear")
    draw(top, (-0.5, width - 0.5, -0.5, height - 0.5), 1.6, 0.8)
    top.legend(loc="lower right", fontsize=8, framealpha=0.8)
    if title:
        top.set_title(title, fontsize=9)
    # Close-up: a sixth of the width around the middle column, at full resolution.
    half_w = max(20, width // 12)
    centre = width // 2
    row = np.nan
    if detected is not None and len(detected.columns):
        row = float(np.interp(centre, detected.columns, detected.rows))
    if not math.isfinite(row):
        row = height / 2.0
    half_h = half_w / 3.0
    c0, c1 = max(0, centre - half_w), min(width, centre + half_w)
    r0, r1 = int(max(0, row - half_h)), int(min(height, row + half_h))
    bottom.imshow(grey[r0:r1, c0:c1], cmap="gray", extent=(c0 - 0.5, c1 - 0.5, r1 - 0.5, r0 - 0.5),
                  interpolation="nearest")
    draw(bottom, (c0 - 0.5, c1 - 0.5, r0 - 0.5, r1 - 0.5), 4.0, 1.5)
    bottom.set_title(f"close-up, full resolution: columns {c0}-{c1}, rows {r0}-{r1}", fontsize=8)
    figure.tight_layout(pad=0.3)
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png")
    plt.close(figure)
    atomic_write_bytes(Path(path), buffer.getvalue())
    return Path(path)


def draw_horizon(path: Path, image: np.ndarray, skyline, title: str = "", max_width_px: int = 1600) -> Path:
    """The image (scaled to at most ``max_width_px`` wide) with its horizon drawn, as PNG."""
    grey = image
    if grey.ndim == 3:
        grey = cv2.cvtColor(grey[..., :3] if grey.shape[2] == 4 else grey, cv2.COLOR_BGR2GRAY)
    grey = grey.astype(np.float32)
    low, high = np.percentile(grey, [0.5, 99.5])
    grey = np.clip((grey - low) / max(high - low, 1e-9) * 255.0, 0, 255).astype(np.uint8)
    scale = min(1.0, max_width_px / grey.shape[1])
    if scale < 1.0:
        grey = cv2.resize(grey, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
    picture = cv2.cvtColor(grey, cv2.COLOR_GRAY2BGR)
    points = np.column_stack([(skyline.columns + 0.5) * scale - 0.5, (skyline.rows + 0.5) * scale - 0.5])
    shift = 4  # sub-pixel drawing
    cv2.polylines(picture, [np.round(points * (1 << shift)).astype(np.int32)], False, (0, 0, 255), 1,
                  cv2.LINE_AA, shift)
    if title:
        cv2.putText(picture, title, (6, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 255, 255), 1, cv2.LINE_AA)
    ok, data = cv2.imencode(".png", picture)
    if not ok:  # pragma: no cover - OpenCV always encodes a BGR uint8 image
        raise BadInputError("--plot", f"could not encode {path}")
    atomic_write_bytes(Path(path), data.tobytes())
    return Path(path)


def write_elements_plot(path: Path, dsm, elements) -> None:
    """PNG: the skyline profile (elevation vs azimuth) and a map of the DSM with the elements."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from seacam.geometry import geodetic_to_crs

    fig, (profile, chart) = plt.subplots(1, 2, figsize=(13, 5), gridspec_kw={"width_ratios": [1.6, 1]})
    az = np.degrees(elements.azimuth_rad)
    el = np.degrees(elements.elevation_rad)
    sea = elements.is_sea_horizon
    profile.plot(az, el, lw=0.8, color="k", label="skyline")
    if sea.any():
        profile.plot(az[sea], el[sea], ".", ms=2, color="tab:blue", label="sea horizon")
    profile.set_xlabel("true azimuth (deg)")
    profile.set_ylabel("apparent elevation (deg)")
    profile.set_xlim(0, 360)
    profile.set_title(f"skyline from {elements.lat_deg:.5f}, {elements.lon_deg:.5f}, {elements.alt_m:g} m")
    profile.legend(loc="upper right", fontsize=8)
    profile.grid(alpha=0.3)
    left, bottom, right, top = dsm.bounds
    step = max(1, max(dsm.shape) // 1500)
    heights = dsm.heights_m[::step, ::step]
    image = chart.imshow(heights, extent=(left / 1e3, right / 1e3, bottom / 1e3, top / 1e3),
                         cmap="terrain", vmin=min(0.0, float(np.nanmin(heights))) if np.isfinite(heights).any() else 0)
    fig.colorbar(image, ax=chart, label="height (m)", shrink=0.8)
    x, y = geodetic_to_crs(elements.element_lat_deg, elements.element_lon_deg, dsm.crs)
    x0, y0 = geodetic_to_crs(elements.lat_deg, elements.lon_deg, dsm.crs)
    chart.scatter(np.asarray(x)[~sea] / 1e3, np.asarray(y)[~sea] / 1e3, s=1, c="r", label="skyline elements")
    chart.plot(float(x0) / 1e3, float(y0) / 1e3, "k^", ms=7, label="camera")
    chart.set_xlim(left / 1e3, right / 1e3)
    chart.set_ylim(bottom / 1e3, top / 1e3)
    chart.set_xlabel(f"x (km, {dsm.crs.name})")
    chart.set_ylabel("y (km)")
    chart.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=90)
    plt.close(fig)
    atomic_write_bytes(path, buffer.getvalue())
