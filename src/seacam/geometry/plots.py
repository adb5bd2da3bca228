"""Pictures of camera geometry: the footprint on the sea, and points drawn on a photo."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from seacam.geometry.camera import Camera  # noqa: E402

__all__ = ["plot_footprint", "annotate_photo"]


def plot_footprint(camera: Camera, path: Path, title: str = "") -> Path:
    """Map (east, north metres) of the sensor footprint with lines at every tenth of the
    image height, the camera's foot and the image centre's ground point; written as PNG."""
    k = camera.intrinsics
    polygon = camera.footprint_ned(64)
    figure, axes = plt.subplots(figsize=(6.4, 5.6), dpi=110)
    closed = np.vstack([polygon, polygon[:1]])
    axes.fill(closed[:, 1], closed[:, 0], color="#9ecae1", alpha=0.5, label="footprint on the sea")
    axes.plot(closed[:, 1], closed[:, 0], color="#3182bd", lw=1)
    columns = np.linspace(-0.5, k.width - 0.5, 9)
    for row in np.linspace(-0.5, k.height - 0.5, 11):
        line = camera.back_project_sea(np.column_stack([columns, np.full_like(columns, row)]))
        axes.plot(line[:, 1], line[:, 0], color="#3182bd", lw=0.5, alpha=0.7)
    centre = camera.back_project_sea([[k.cx, k.cy]])[0]
    axes.plot([0], [0], "k^", label="camera foot")
    if np.isfinite(centre).all():
        axes.plot([centre[1]], [centre[0]], "r+", ms=12, label="image centre")
    axes.set_xlabel("east (m)")
    axes.set_ylabel("north (m)")
    axes.set_aspect("equal", adjustable="datalim")
    axes.grid(alpha=0.3)
    axes.legend(loc="best", fontsize=8)
    axes.set_title(title or f"{camera.spec.name}, {camera.altitude_m:.0f} m", fontsize=9)
    figure.tight_layout()
    figure.savefig(path)
    plt.close(figure)
    return Path(path)


def annotate_photo(image_bgr: np.ndarray, pixels: np.ndarray, labels: list[str], path: Path) -> Path:
    """Draw labelled circles at ``pixels`` (N, 2) on a photo and write it (PNG/JPEG)."""
    import cv2

    canvas = image_bgr.copy()
    scale = max(1, int(round(max(canvas.shape[:2]) / 700)))
    for (u, v), label in zip(np.asarray(pixels, float), labels):
        if not np.isfinite([u, v]).all():
            continue
        centre = (int(round(u)), int(round(v)))
        cv2.circle(canvas, centre, 9 * scale, (0, 0, 255), 2 * scale)
        cv2.putText(canvas, label, (centre[0] + 12 * scale, centre[1] - 8 * scale), cv2.FONT_HERSHEY_SIMPLEX,
                    0.5 * scale, (0, 0, 255), scale, cv2.LINE_AA)
    cv2.imwrite(str(path), canvas)
    return Path(path)
