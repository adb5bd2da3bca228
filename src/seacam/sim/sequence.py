"""Rendering a scene's frames to a folder: images, truth, COCO, a manifest; resumable.

The manifest (``manifest.json``) records the scene, the seed and, per finished frame,
the SHA-256 of its image and truth. A rerun with the same scene and seed skips every
frame whose files exist and match it, so a long render picks up where it stopped;
another scene or seed in the same folder needs ``force``. (Self-contained on purpose:
one function to swap onto the shared batch runner of seacam.io.)
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Callable

import cv2
import numpy as np

from seacam.errors import BadInputError
from seacam.io import atomic_write_bytes, atomic_write_text, dumps_json
from seacam.sim.render import SceneRenderer
from seacam.sim.scene import SeaScene
from seacam.sim.truth import coco_dataset, frame_names, frame_truth

__all__ = ["render_sequence", "write_video"]

MANIFEST = "manifest.json"


def _sha(path: Path) -> str | None:
    return hashlib.sha256(path.read_bytes()).hexdigest() if path.is_file() else None


def _png(image: np.ndarray) -> bytes:
    ok, encoded = cv2.imencode(".png", image[:, :, ::-1] if image.ndim == 3 else image)
    if not ok:
        raise BadInputError("--out", "could not encode a PNG")
    return encoded.tobytes()


def render_sequence(scene: SeaScene, out_dir: Path, frames: int | None = None, seed: int | None = None,
                    force: bool = False, progress: Callable[[int, int, bool], None] | None = None) -> dict:
    """Render frames 0..frames-1 of ``scene`` into ``out_dir``; returns the manifest.

    ``progress(done, total, skipped)`` is called after each frame.
    """
    out_dir = Path(out_dir)
    total = scene.frames if frames is None else int(frames)
    if total < 1:
        raise BadInputError("--frames", f"must be >= 1, got {frames}")
    seed = scene.seed if seed is None else int(seed)
    key = {"scene": scene.name, "source": scene.source, "seed": seed, "kind": scene.kind,
           "scene_description": scene.description}
    manifest_path = out_dir / MANIFEST
    done: dict = {}
    if manifest_path.is_file():
        try:
            old = json.loads(manifest_path.read_text())
        except json.JSONDecodeError:
            old = {}
        if {k: old.get(k) for k in key} == key:
            done = old.get("frames", {})
        elif not force:
            raise BadInputError("--out", f"{out_dir} holds a render of another scene or seed "
                                f"({old.get('scene')!r}, seed {old.get('seed')}); use --force to overwrite")
    elif out_dir.exists() and any(out_dir.glob("frame_*")) and not force:
        raise BadInputError("--out", f"{out_dir} holds frames but no manifest; use --force to overwrite")
    renderer = SceneRenderer(scene, seed)
    truths = []
    for index in range(total):
        image_name, truth_name, labels_name = frame_names(index)
        record = done.get(str(index))
        if (record and _sha(out_dir / image_name) == record["image_sha256"]
                and _sha(out_dir / truth_name) == record["truth_sha256"]):
            truths.append(json.loads((out_dir / truth_name).read_text()))
            if progress:
                progress(index + 1, total, True)
            continue
        frame = renderer.render(index)
        truth = frame_truth(scene, index, frame, image_name, labels_name)
        image_bytes = _png(frame.image)
        truth_text = dumps_json(truth, indent=1)
        atomic_write_bytes(out_dir / image_name, image_bytes)
        atomic_write_bytes(out_dir / labels_name, _png(frame.labels))
        atomic_write_text(out_dir / truth_name, truth_text)
        done[str(index)] = {"image_sha256": hashlib.sha256(image_bytes).hexdigest(),
                            "truth_sha256": hashlib.sha256(truth_text.encode()).hexdigest()}
        truths.append(json.loads(truth_text))
        if index % 10 == 9 or index == total - 1:
            atomic_write_text(manifest_path, dumps_json({**key, "frames_total": total, "frames": done}))
        if progress:
            progress(index + 1, total, False)
    manifest = {**key, "frames_total": total, "frames": done}
    atomic_write_text(manifest_path, dumps_json(manifest))
    atomic_write_text(out_dir / "coco.json", dumps_json(coco_dataset(truths), indent=None))
    return manifest


def write_video(out_dir: Path, frames: int, video_path: Path, fps: float) -> None:
    """An MP4 (mp4v) of the rendered frames; 16-bit thermal frames are stretched to 8 bit
    by the first frame's 0.5-99.5 % grey levels, the same for every frame."""
    writer = None
    stretch = None
    for index in range(frames):
        image = cv2.imread(str(Path(out_dir) / frame_names(index)[0]), cv2.IMREAD_UNCHANGED)
        if image.dtype == np.uint16:
            if stretch is None:
                stretch = np.percentile(image, [0.5, 99.5])
            lo, hi = stretch
            image = np.clip((image.astype(np.float32) - lo) / max(hi - lo, 1.0) * 255, 0, 255).astype(np.uint8)
        if image.ndim == 2:
            image = cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
        if writer is None:
            video_path.parent.mkdir(parents=True, exist_ok=True)
            writer = cv2.VideoWriter(str(video_path), cv2.VideoWriter_fourcc(*"mp4v"), fps,
                                     (image.shape[1], image.shape[0]))
            if not writer.isOpened():
                raise BadInputError("--video", f"cannot write {video_path}")
        writer.write(image)
    if writer is not None:
        writer.release()
