"""Rendering a scene's frames to a folder: images, truth, COCO; resumable.

The frames are the items of seacam.io's batch runner (:func:`seacam.io.batch.run_batch`):
each writes its image, label mask and truth JSON and gives one row of the truth table
``truth.csv`` (frame, time, file names, SHA-256 of image and truth, objects); the runner
keeps the manifest (``truth.csv.manifest.json``: scene, seed) and the journal of finished
frames, so a stopped render resumes where it stopped, repeating no frame, and a rerun with
another scene or seed in the same folder is refused (``force`` starts over). Every frame
renders to the same bytes alone or in a sequence (the seeds of :mod:`seacam.sim.render`).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from seacam.errors import BadInputError
from seacam.io import atomic_write_bytes, atomic_write_text, dumps_json
from seacam.io.batch import BatchOptions, BatchResult, Item, Table, run_batch
from seacam.io.manifest import Manifest
from seacam.sim import video
from seacam.sim.render import SceneRenderer
from seacam.sim.scene import SeaScene
from seacam.sim.truth import coco_dataset, frame_names, frame_truth

__all__ = ["render_sequence", "write_video", "TRUTH_TABLE", "TRUTH_HEADER"]

TRUTH_TABLE = "truth.csv"
TRUTH_HEADER = ["frame", "time_s", "image", "labels", "truth", "image_sha256", "truth_sha256", "objects"]


def _png(image: np.ndarray) -> bytes:
    ok, encoded = cv2.imencode(".png", image[:, :, ::-1] if image.ndim == 3 else image)
    if not ok:
        raise BadInputError("--out", "could not encode a PNG")
    return encoded.tobytes()


@dataclass
class _RenderContext:
    """What every frame needs: the scene, the folder, the seed; the renderer (its wave
    field) is built once per process and not pickled to other workers."""

    scene: SeaScene
    out_dir: Path
    seed: int
    renderer: SceneRenderer | None = field(default=None, repr=False)

    def __getstate__(self):
        return {**self.__dict__, "renderer": None}


def _render_frame(context: _RenderContext, index: int, previous) -> tuple[list]:
    """Render frame ``index``, write its image, labels and truth; its truth-table row."""
    if context.renderer is None:
        context.renderer = SceneRenderer(context.scene, context.seed)
    image_name, truth_name, labels_name = frame_names(index)
    frame = context.renderer.render(index)
    truth = frame_truth(context.scene, index, frame, image_name, labels_name)
    image_bytes = _png(frame.image)
    truth_text = dumps_json(truth, indent=1)
    atomic_write_bytes(context.out_dir / image_name, image_bytes)
    atomic_write_bytes(context.out_dir / labels_name, _png(frame.labels))
    atomic_write_text(context.out_dir / truth_name, truth_text)
    return ([[index, frame.time_s, image_name, labels_name, truth_name, hashlib.sha256(image_bytes).hexdigest(),
              hashlib.sha256(truth_text.encode()).hexdigest(), len(frame.views)]],)


def render_sequence(scene: SeaScene, out_dir: Path, frames: int | None = None, seed: int | None = None,
                    force: bool = False, progress: bool = True) -> BatchResult:
    """Render frames 0..frames-1 of ``scene`` into ``out_dir`` (with ``coco.json`` of all of
    them); returns the runner's result (``new``: the frames rendered now, ``resumed``: those
    an earlier run had done)."""
    out_dir = Path(out_dir)
    total = scene.frames if frames is None else int(frames)
    if total < 1:
        raise BadInputError("--frames", f"must be >= 1, got {frames}")
    seed = scene.seed if seed is None else int(seed)
    if out_dir.exists() and not out_dir.is_dir():
        raise BadInputError("--out", "is a file, not a folder", str(out_dir))
    table = out_dir / TRUTH_TABLE
    if not force and not table.exists() and any(out_dir.glob("frame_*")):
        raise BadInputError("--out", "holds frames but no truth table of the run that wrote them; use --force to "
                                     "overwrite", str(out_dir))
    out_dir.mkdir(parents=True, exist_ok=True)
    settings = {"scene": scene.name, "source": scene.source, "seed": seed, "kind": scene.kind,
                "scene_description": scene.description}
    items = [Item(frame_names(index)[0], index) for index in range(total)]
    result = run_batch(items, _render_frame, _RenderContext(scene, out_dir, seed),
                       [Table(table, TRUTH_HEADER)],
                       Manifest("seacam sim render", settings, flags={"scene": "SCENE", "source": "SCENE",
                                                                      "kind": "SCENE", "scene_description": "SCENE",
                                                                      "seed": "--seed"}),
                       BatchOptions(force=force, progress=progress, label=scene.name))
    if result.failed:
        raise BadInputError("SCENE", f"frame {result.failed[0]['file']}: {result.failed[0]['error']}")
    truths = [json.loads((out_dir / row["truth"]).read_text()) for row in result.records()]
    atomic_write_text(out_dir / "coco.json", dumps_json(coco_dataset(truths), indent=None))
    return result


def write_video(out_dir: Path, frames: int, video_path: Path, fps: float) -> None:
    """An MP4 of frames 0..frames-1 rendered into ``out_dir`` (:func:`seacam.sim.video.write_video`)."""
    video.write_video([Path(out_dir) / frame_names(index)[0] for index in range(frames)], Path(video_path), fps)
