"""Camera roll, pitch and yaw from the skyline and a DSM's skyline elements (thesis 3.2.3-3.2.4).

The synthetic skyline is the skyline elements projected with the camera model (3.2.3).
Its distance to the detected skyline, e_skyline, is measured at the synthetic points: the
detected skyline's row is linearly interpolated at each synthetic point's column and the
vertical distance taken (the detected skyline is dense, one row per image column, while
the synthetic one is sparse, one point per profile, so this direction compares exact
samples with exact samples).

The estimate (3.2.4):

1. yaw by a coarse-to-fine grid search: 0-360 deg at 1 deg, then +-3 deg at 0.1 deg
   around the best few, then +-0.2 deg at 0.005 deg around the best; at every grid yaw
   the roll and pitch are updated from the skylines' shapes (eqs. 3.9-3.11). A tracked
   sequence starts each frame from the previous estimate and skips the global stage.
   Every stage is one vectorised pass over all grid yaws (:mod:`.yaw_search`).
2. a joint least-squares refinement of the three angles on the skyline residuals
   (robust Cauchy loss, iteratively reweighted Gauss-Newton with a Levenberg safeguard,
   Jacobian from the projection) for precision below the grid.
3. a yaw-uniqueness figure ``1 - e_best / e_alt``: the best cost against the best cost
   more than ``uniqueness_exclusion_deg`` away. Flat or ambiguous skylines (open sea, a
   repeating ridge) score near 0 and yaw is then reported unobservable (NaN, never a
   guess) while roll and pitch are still fitted, to the sea horizon if that is all there is.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np
from scipy.ndimage import median_filter

from seacam.attitude.estimator.refine import RefinementMixin
from seacam.attitude.estimator.types import AttitudeEstimate, AttitudeGuess, EstimateConfig
from seacam.attitude.estimator.yaw_search import (
    Candidates,
    PreparedElements,
    SkylineTable,
    evaluate,
    project_w,
)
from seacam.errors import BadInputError
from seacam.geometry import camera_attitude, camera_attitude_deg

__all__ = [
    "EstimateConfig",
    "AttitudeGuess",
    "AttitudeEstimate",
    "AttitudeEstimator",
    "estimate_attitude",
    "estimate_sequence",
    "synthetic_skyline",
    "e_skyline",
]

_TWO_PI = 2.0 * math.pi


def _skyline_arrays(skyline) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(columns, rows, confidence) of a DetectedSkyline-like object or a (columns, rows[,
    confidence]) tuple / (M, 2) array."""
    if hasattr(skyline, "columns") and hasattr(skyline, "rows"):
        columns, rows = skyline.columns, skyline.rows
        confidence = getattr(skyline, "confidence", None)
    elif isinstance(skyline, np.ndarray) and skyline.ndim == 2 and skyline.shape[1] == 2:
        columns, rows, confidence = skyline[:, 0], skyline[:, 1], None
    else:
        try:
            parts = tuple(skyline)
        except TypeError:
            raise BadInputError("skyline", f"must be a DetectedSkyline or (columns, rows), got {type(skyline).__name__}") from None
        if len(parts) not in (2, 3):
            raise BadInputError("skyline", f"must be (columns, rows[, confidence]), got {len(parts)} arrays")
        columns, rows = parts[0], parts[1]
        confidence = parts[2] if len(parts) == 3 else None
    columns = np.asarray(columns, dtype=np.float64).ravel()
    rows = np.asarray(rows, dtype=np.float64).ravel()
    if columns.shape != rows.shape:
        raise BadInputError("skyline", f"columns and rows differ in length: {columns.size} vs {rows.size}")
    confidence = (np.ones_like(columns) if confidence is None
                  else np.asarray(confidence, dtype=np.float64).ravel())
    if confidence.shape != columns.shape:
        raise BadInputError("skyline", f"confidence has {confidence.size} values for {columns.size} columns")
    return columns, rows, confidence


def synthetic_skyline(elements, camera) -> np.ndarray:
    """The synthetic skyline (3.2.3): skyline elements projected with ``camera`` (its
    attitude, intrinsics and distortion), points outside the image dropped.

    Returns (M, 2) pixels (u, v), sorted by column.
    """
    pixels = camera.project_directions(elements.directions_ned())
    pixels = pixels[np.isfinite(pixels).all(axis=1) & camera.intrinsics.contains(pixels)]
    return pixels[np.argsort(pixels[:, 0], kind="stable")]


def e_skyline(skyline, synthetic_pixels: np.ndarray, width: int, max_gap_px: float = 4.0) -> tuple[float, int]:
    """e_skyline (3.2.4): mean vertical distance, px, from each synthetic point (M, 2) to the
    detected skyline interpolated at its column; and the number of points compared."""
    columns, rows, confidence = _skyline_arrays(skyline)
    table = SkylineTable(columns, rows, confidence, width, max_gap_px)
    pixels = np.asarray(synthetic_pixels, dtype=np.float64).reshape(-1, 2)
    detected, _, _ = table.lookup(pixels[:, 0])
    good = np.isfinite(detected)
    if not good.any():
        return float("nan"), 0
    return float(np.mean(np.abs(detected[good] - pixels[good, 1]))), int(good.sum())


def _grid(center_rad: float, half_deg: float, step_deg: float) -> np.ndarray:
    n = int(round(half_deg / step_deg))
    return center_rad + np.radians(step_deg) * np.arange(-n, n + 1)


def _angle_gap(a: np.ndarray, b: float) -> np.ndarray:
    """Absolute circular difference of angles (radians)."""
    return np.abs((np.asarray(a) - b + math.pi) % _TWO_PI - math.pi)


class AttitudeEstimator(RefinementMixin):
    """The estimator for one camera at one position: elements prepared once, many images.

    Parameters
    ----------
    elements : SkylineElements
        The DSM's skyline elements seen from the camera's position.
    camera : Camera
        Intrinsics and lens distortion used for the synthetic skyline (its attitude is
        ignored).
    config : EstimateConfig
    """

    def __init__(self, elements, camera, config: EstimateConfig = EstimateConfig()):
        self.prepared = PreparedElements.from_elements(elements)
        if self.prepared.n == 0:
            raise BadInputError("elements", "no skyline elements")
        # The search charges a synthetic point in the image where no skyline was found;
        # within ``top_band_px`` of the top edge a skyline cannot be told from one just
        # above the frame, so the kernels work in rows shifted up by that band (the
        # table's rows too): their "in the image" starts below it.
        self.camera_intrinsics = camera.intrinsics
        self.intrinsics = replace(camera.intrinsics, cy=camera.intrinsics.cy - config.top_band_px)
        self.distortion = camera.distortion
        self.config = config
        self.element_scale = self._element_scale(elements)
        height = self.intrinsics.height
        self.clip_px = float(config.clip_px) if config.clip_px is not None else max(5.0, 0.02 * height)
        # Grid yaws up to half a step off the truth see the skyline shifted by
        # f tan(step / 2) px: the global stage's clip must not flatten that basin.
        self.global_clip_px = max(self.clip_px, 1.5 * self.intrinsics.fx
                                  * math.tan(math.radians(config.global_step_deg) / 2.0))
        self.retrack_px = (config.retrack_residual_px if config.retrack_residual_px is not None
                           else 0.5 * self.clip_px)
        self._border = self._border_rays()
        self._half_windows: dict = {}
        margin = math.radians(1.0)
        self._band = (float(self.prepared.elevation_rad.min()) - margin,
                      float(self.prepared.elevation_rad.max()) + margin)
        # The 1-degree global stage needs no more than ~64 points per view.
        in_view = self.prepared.n * self.half_window_rad(0.0, 0.0, 0.0) / math.pi
        self.global_prepared = self.prepared.every(max(1, int(in_view // 64)))

    # -------------------------------------------------------------- preparation
    def _element_scale(self, elements) -> np.ndarray:
        """Per prepared element, detect_sigma / sigma_i of the refinement's weights
        (EstimateConfig): 1 for the sea horizon, smaller the nearer or rougher a land element."""
        cell_m = getattr(elements, "dsm_cell_m", None)
        cell_m = float(cell_m) if cell_m is not None and np.isfinite(cell_m) else 0.0
        roughness_m = getattr(elements, "dsm_roughness_m", None)
        roughness_m = (np.zeros(self.prepared.n) if roughness_m is None
                       else np.asarray(roughness_m, dtype=np.float64)[self.prepared.order])
        roughness_m = np.where(np.isfinite(roughness_m), roughness_m, 0.0)
        h_sigma_m = np.hypot(self.config.dsm_sigma_cells * cell_m, self.config.dsm_roughness_factor * roughness_m)
        # an element closer than a cell is no better placed than one a cell away; rows are
        # elevations, so fy
        distance_m = np.maximum(self.prepared.ground_distance_m, max(cell_m, 1.0))
        dsm_px = self.intrinsics.fy * h_sigma_m / distance_m
        dsm_px = np.where(self.prepared.is_sea_horizon | ~np.isfinite(dsm_px), 0.0, dsm_px)
        sigma = self.config.detect_sigma_px
        # what the verdict expects: the detection noise and the DSM's cell alone (the
        # roughness term ranks the points; its scale is not calibrated)
        cell_px = self.intrinsics.fy * self.config.dsm_sigma_cells * cell_m / distance_m
        cell_px = np.where(self.prepared.is_sea_horizon | ~np.isfinite(cell_px), 0.0, cell_px)
        self.expected_sigma_px = np.hypot(sigma, cell_px)
        return sigma / np.sqrt(sigma ** 2 + dsm_px ** 2)

    def _border_rays(self) -> np.ndarray:
        """Unit camera-frame rays (N, 3) through the image border."""
        w, h = self.intrinsics.width, self.intrinsics.height
        n = 256
        s = np.linspace(0.0, 1.0, n)
        u = np.concatenate([s * (w - 1), s * (w - 1), np.zeros(n), np.full(n, w - 1.0)])
        v = np.concatenate([np.zeros(n), np.full(n, h - 1.0), s * (h - 1), s * (h - 1)])
        normalized = self.distortion.undistort(np.column_stack([u, v]), self.camera_intrinsics)
        rays = np.column_stack([normalized, np.ones(len(u))])
        return rays / np.linalg.norm(rays, axis=1, keepdims=True)

    def half_window_rad(self, pitch_rad: float, roll_rad: float, slack_rad: float) -> float:
        """Half-width in azimuth of the elements any candidate within ``slack_rad`` of
        (pitch, roll) can see: the widest azimuth of the image border's rays, + 2 deg."""
        key = (round(pitch_rad, 3), round(roll_rad, 3), round(slack_rad, 3))
        if key in self._half_windows:
            return self._half_windows[key]
        offsets = np.array([-slack_rad, 0.0, slack_rad])
        pitch = np.clip(pitch_rad + offsets, -math.pi / 2, math.pi / 2)[:, None, None]
        roll = (roll_rad + offsets)[None, :, None]
        x, y, z = (self._border[:, i] for i in range(3))
        # w = Rx(pitch) Rz(roll) ray (thesis frame: east, down, north), yaw 0
        cr, sr = np.cos(roll), np.sin(roll)
        bx, by = cr * x - sr * y, sr * x + cr * y
        cp, sp = np.cos(pitch), np.sin(pitch)
        wy, wz = cp * by - sp * z, sp * by + cp * z
        horizontal = np.hypot(bx, wz)
        # Only border rays at the elements' elevations bound the window.
        elevation = np.arctan2(-wy, horizontal)
        band = (elevation >= self._band[0]) & (elevation <= self._band[1])
        if np.any(horizontal < 0.17):  # within ~80 deg of zenith or nadir: all around
            value = math.pi
        else:
            azimuth = np.abs(np.arctan2(bx, wz))
            widest = azimuth[band] if band.any() else azimuth
            value = min(math.pi, float(np.max(widest)) + math.radians(2.0))
        self._half_windows[key] = value
        return value

    def table(self, skyline) -> SkylineTable:
        """The detected skyline as a lookup table (image rows); BadInputError if it has too
        few points."""
        return self._table(skyline, 0.0)

    def _table(self, skyline, row_offset_px: float) -> SkylineTable:
        """:meth:`table` with its rows moved by ``-row_offset_px``: the kernels' rows (their
        camera's principal point moved up by ``top_band_px``, see ``__init__``)."""
        columns, rows, confidence = _skyline_arrays(skyline)
        good = np.isfinite(columns) & np.isfinite(rows) & np.isfinite(confidence)
        good &= confidence >= self.config.min_confidence
        if not np.any(confidence[good] > 0):
            confidence = np.ones_like(confidence)  # no confidences at all: weigh all alike
        if good.sum() < self.config.min_points:
            raise BadInputError("skyline", f"no skyline found: {int(good.sum())} usable columns, "
                                f"need at least {self.config.min_points}")
        columns, rows, confidence = columns[good], rows[good], confidence[good]
        order = np.argsort(columns, kind="stable")
        columns, rows, confidence = columns[order], rows[order], confidence[order]
        if self.config.despike_columns > 1 and columns.size > self.config.despike_columns:
            # Spikes (a bird, a mast, a detector slip) a few columns wide would pull the fit.
            smooth = median_filter(rows, size=self.config.despike_columns, mode="nearest")
            deviation = np.abs(rows - smooth)
            limit = max(self.config.despike_px, 5.0 * 1.4826 * float(np.median(deviation)))
            keep = deviation <= limit
            columns, rows, confidence = columns[keep], rows[keep], confidence[keep]
        gap = self.config.max_gap_px
        if gap is None:
            spacing = np.diff(columns)
            gap = max(4.0, 3.0 * float(np.median(spacing))) if spacing.size else 4.0
        return SkylineTable(columns, rows - row_offset_px, confidence, self.intrinsics.width, gap)

    # ------------------------------------------------------------------- stages
    def _stage(self, table, yaw, pitch, roll, n_iterations, half_window, prepared=None,
               clip_px=None) -> Candidates:
        yaw = np.atleast_1d(np.asarray(yaw, float))
        cand = Candidates(yaw, np.broadcast_to(pitch, yaw.shape).astype(float),
                          np.broadcast_to(roll, yaw.shape).astype(float))
        return evaluate(prepared or self.prepared, cand, half_window, table, self.intrinsics, self.distortion,
                        clip_px or self.clip_px, self.config.min_points, n_iterations)

    def _local(self, table, seeds: Candidates, half_window, probes_rad=()) -> tuple[Candidates, Candidates]:
        """Coarse then fine stage around the seeds; returns (coarse, fine) evaluations."""
        c = self.config
        offsets = np.concatenate([_grid(0.0, c.coarse_half_deg, c.coarse_step_deg), np.asarray(probes_rad, float)])
        yaw = (seeds.yaw[:, None] + offsets[None, :]).ravel()
        pitch = np.repeat(seeds.pitch, offsets.size)
        roll = np.repeat(seeds.roll, offsets.size)
        coarse = self._stage(table, yaw, pitch, roll, c.n_iterations_local, half_window)
        k = int(np.argmin(coarse.cost))
        fine_yaw = _grid(coarse.yaw[k], c.fine_half_deg, c.fine_step_deg)
        fine = self._stage(table, fine_yaw, coarse.pitch[k], coarse.roll[k], c.n_iterations_local, half_window)
        return coarse, fine

    def _global(self, table, pitch0, roll0, half_window) -> tuple[Candidates, list[Candidates]]:
        c = self.config
        yaw = np.radians(np.arange(0.0, 360.0, c.global_step_deg))
        everything = self._stage(table, yaw, pitch0, roll0, c.n_iterations_global, half_window,
                                 self.global_prepared, self.global_clip_px)
        order = np.argsort(everything.cost, kind="stable")
        exclusion = math.radians(c.uniqueness_exclusion_deg)
        chosen: list[int] = []
        for i in order:
            if not np.isfinite(everything.cost[i]) or len(chosen) >= c.n_seeds:
                break
            if all(_angle_gap(everything.yaw[i], everything.yaw[j]) > exclusion for j in chosen):
                chosen.append(int(i))
        if not chosen:
            raise BadInputError("skyline", "no yaw makes the synthetic skyline meet the detected one "
                                "(is the skyline in the image, the position and camera right?)")
        seeds = Candidates(everything.yaw[chosen], everything.pitch[chosen], everything.roll[chosen])
        return everything, [seeds]

    def cost(self, table, yaw, pitch, roll) -> float:
        """The search's clipped cost of one attitude (no roll/pitch updates; ``table`` in
        the kernels' rows, as :meth:`estimate` makes it)."""
        return float(self._stage(table, np.array([yaw]), pitch, roll, 0,
                                 self.half_window_rad(pitch, roll, 0.0)).cost[0])

    # ------------------------------------------------------------------- public
    def estimate(self, skyline, init: AttitudeGuess | None = None) -> AttitudeEstimate:
        """Estimate the camera attitude from one image's detected skyline.

        Parameters
        ----------
        skyline : DetectedSkyline or (columns, rows[, confidence])
            The skyline found in the image, pixels.
        init : AttitudeGuess, optional
            Start (default: roll = pitch = 0, global yaw search).
        """
        start = time.perf_counter()
        init = init or AttitudeGuess()
        c = self.config
        table = self._table(skyline, c.top_band_px)
        context = self._skyline_context(skyline, table)
        pitch0, roll0 = math.radians(init.pitch_deg), math.radians(init.roll_deg)
        exclusion = math.radians(c.uniqueness_exclusion_deg)
        if init.yaw_known:
            yaw = math.radians(init.yaw_deg)
            seed = self._stage(table, np.array([yaw]), pitch0, roll0, 3 * c.n_iterations_global + 3,
                               self.half_window_rad(pitch0, roll0, math.radians(20)))
            x, residual, n = self._finish(table, seed.yaw[0], seed.pitch[0], seed.roll[0], True)
            return self._result(table, context, x, residual, n, True, float("nan"), "known-yaw", start)
        mode = "tracking" if init.yaw_deg is not None else "global"
        if mode == "tracking":
            half = self.half_window_rad(pitch0, roll0, math.radians(5))
            ring = np.radians(np.arange(c.uniqueness_exclusion_deg + 1.0, c.uniqueness_exclusion_deg + 8.0))
            seeds = Candidates(np.array([math.radians(init.yaw_deg)]), np.array([pitch0]), np.array([roll0]))
            coarse, fine = self._local(table, seeds, half, np.concatenate([ring, -ring]))
            evaluated = [coarse, fine]
            k = int(np.argmin(fine.cost))
            if np.isfinite(fine.cost[k]):
                x, residual, n = self._finish(table, fine.yaw[k], fine.pitch[k], fine.roll[k], False)
                if residual <= self.retrack_px:
                    return self._decide(table, context, x, residual, n, evaluated, exclusion, mode, start)
            mode = "global"  # lost track: search from scratch
        half = self.half_window_rad(pitch0, roll0, math.radians(20))
        everything, (seeds,) = self._global(table, pitch0, roll0, half)
        # A few more roll/pitch updates settle each seed before its local search.
        seeds = self._stage(table, seeds.yaw, seeds.pitch, seeds.roll, 2 * c.n_iterations_global, half)
        coarse, fine = self._local(table, seeds, half)
        k = int(np.argmin(fine.cost))
        x, residual, n = self._finish(table, fine.yaw[k], fine.pitch[k], fine.roll[k], False)
        return self._decide(table, context, x, residual, n, [everything, seeds, coarse, fine], exclusion, mode, start)

    def _finish(self, table, yaw, pitch, roll, fix_yaw):
        if self.config.refine:
            return self.refine(table, yaw, pitch, roll, fix_yaw)
        x = np.array([yaw, pitch, roll])
        w, _ = self._selection(table, x)
        _, v, rows, _, _ = self._residuals(table, w, x)
        good = np.isfinite(rows)
        return x, float(np.mean(np.abs(rows[good] - v[good]))) if good.any() else float("nan"), int(good.sum())

    def _decide(self, table, context, x, residual, n, evaluated, exclusion, mode, start) -> AttitudeEstimate:
        """Yaw uniqueness; an unobservable yaw is dropped and roll/pitch refitted without it."""
        best = self.cost(table, *x)
        alternatives = [cand.cost[_angle_gap(cand.yaw, x[0]) > exclusion] for cand in evaluated]
        alt = np.concatenate(alternatives) if alternatives else np.array([])
        alt = alt[np.isfinite(alt)]
        if alt.size == 0:
            uniqueness = 1.0
        else:
            e_alt = float(alt.min())
            uniqueness = float(np.clip(1.0 - best / e_alt, 0.0, 1.0)) if e_alt > 0 else 0.0
        observable = uniqueness >= self.config.min_yaw_uniqueness
        if not observable:
            x, residual, n = self._finish(table, x[0], x[1], x[2], True)
        return self._result(table, context, x, residual, n, observable, uniqueness, mode, start)

    def _result(self, table, context, x, residual, n, observable, uniqueness, mode, start) -> AttitudeEstimate:
        if n < self.config.min_points or not math.isfinite(residual):
            raise BadInputError("skyline", f"the synthetic skyline meets the detected one in only {n} "
                                f"points at the best attitude (need {self.config.min_points}): is the "
                                "skyline in the image, and the position and camera right?")
        yaw_deg, pitch_deg, roll_deg = camera_attitude_deg(
            camera_attitude(math.degrees(x[0]), float(np.clip(math.degrees(x[1]), -90, 90)), math.degrees(x[2])))
        quality = self._quality(table, context, x, residual, n, observable, uniqueness)
        return AttitudeEstimate(
            roll_deg=roll_deg, pitch_deg=pitch_deg, yaw_deg=yaw_deg if observable else float("nan"),
            residual_px=residual, n_points=n, yaw_observable=bool(observable),
            yaw_uniqueness=uniqueness, seconds=time.perf_counter() - start,
            search_yaw_deg=yaw_deg, mode=mode, **quality)

    # ------------------------------------------------------------------ verdict
    def _skyline_context(self, skyline, table) -> dict:
        """What the verdict needs from the detected skyline: the share of the width it
        covers and a (width,) mask of the columns where it is above the frame."""
        width = self.intrinsics.width
        above = np.zeros(width, dtype=bool)
        columns = np.asarray(getattr(skyline, "above_frame_columns", np.zeros(0)), dtype=np.float64)
        columns = np.round(columns[np.isfinite(columns)]).astype(int)
        above[columns[(columns >= 0) & (columns < width)]] = True
        return {"skyline_share": float(np.isfinite(table.rows).mean()), "above": above,
                "sky_roughness_ratio": float(getattr(skyline, "sky_roughness_ratio", math.nan)),
                "contrast_spread": float(getattr(skyline, "contrast_spread", math.nan))}

    def _quality(self, table, context, x, residual, n, observable, uniqueness) -> dict:
        """The verdict on a solution x (yaw, pitch, roll): see EstimateConfig."""
        c = self.config
        yaw, pitch, roll = x
        idx, mask = self.prepared.windows(np.array([yaw]), self.half_window_rad(pitch, roll, 0.0))
        index = idx[0][mask[0]]
        u, v, front = (a[0] for a in project_w(self.prepared.w[index][None], [yaw], [pitch], [roll],
                                               self.intrinsics, self.distortion))
        width, height = self.intrinsics.width, self.intrinsics.height
        inside = front & (u >= 0) & (u <= width - 1) & (v >= -0.5) & (v <= height - 0.5)
        columns = np.clip(np.round(np.where(inside, u, 0.0)).astype(int), 0, width - 1)
        in_above = inside & context["above"][columns]
        rows, _, _ = table.lookup(np.where(inside, u, np.nan))
        matched = inside & np.isfinite(rows)
        sigma = self.expected_sigma_px[index[matched]]
        expected = math.sqrt(2.0 / math.pi) * float(np.median(sigma)) if sigma.size else c.detect_sigma_px
        above_share = float(in_above.sum() / max(int(matched.sum() + in_above.sum()), 1))
        land_share = float(np.mean(~self.prepared.is_sea_horizon[index[matched]])) if matched.any() else 0.0
        rejected, doubtful = [], []
        # the residual against what the points' expected errors allow (a coarse DSM seen by
        # a long lens leaves pixels), never below the pixel floors; the typical point
        # (median) tells a wrong fit from a right one with outliers
        median = float(np.median(np.abs(rows[matched] - v[matched]))) if matched.any() else math.inf
        reject_px = max(c.max_residual_px, c.max_residual_ratio * expected)
        doubt_px = max(c.doubtful_residual_px, c.doubtful_residual_ratio * expected)
        if residual > reject_px and median > doubt_px / 2:
            # the user's flag, not the field: this reason is what the command prints
            rejected.append(f"residual {residual:.2f} px > {reject_px:.2f} px (--max-residual-px "
                            f"{c.max_residual_px:g}, or {c.max_residual_ratio:g} x the expected {expected:.2f}; "
                            f"median {median:.2f} px)")
        elif residual > doubt_px:
            doubtful.append(f"residual {residual:.2f} px > {doubt_px:.2f} px (the larger of "
                            f"{c.doubtful_residual_px:g} px and {c.doubtful_residual_ratio:g} x the expected "
                            f"{expected:.2f}; median {median:.2f} px)")
        ratio, spread = context["sky_roughness_ratio"], context["contrast_spread"]
        if ratio > c.max_sky_roughness_ratio:
            rejected.append(f"the image is {ratio:.1f} x rougher above the skyline than below it "
                            f"(> {c.max_sky_roughness_ratio:g}): no sky above it, the photo upside down?")
        if residual > c.doubtful_residual_px and spread < c.min_contrast_spread:
            doubtful.append(f"residual {residual:.2f} px on a skyline whose weakest tenth has "
                            f"{spread:.2f} of the contrast of its strongest (< {c.min_contrast_spread:g}): "
                            "haze, a far ridge faded and a nearer one followed?")
        if above_share > c.max_above_frame_share:
            rejected.append(f"{above_share:.0%} of the synthetic skyline is in the image where the terrain "
                            "is above the frame")
        if n < c.doubtful_points:
            doubtful.append(f"only {n} points used (< {c.doubtful_points})")
        if context["skyline_share"] < c.min_skyline_share:
            doubtful.append(f"the skyline covers {context['skyline_share']:.0%} of the width "
                            f"(< {c.min_skyline_share:.0%})")
        if observable and uniqueness < c.doubtful_yaw_uniqueness:
            doubtful.append(f"yaw uniqueness {uniqueness:.2f} < {c.doubtful_yaw_uniqueness:g}")
        if not observable and land_share > 0.5:
            doubtful.append(f"yaw not unique on a skyline of {land_share:.0%} land")
        verdict = "rejected" if rejected else "doubtful" if doubtful else "ok"
        return {"verdict": verdict, "verdict_reason": "; ".join(rejected + doubtful),
                "expected_residual_px": expected, "median_residual_px": median,
                "skyline_share": context["skyline_share"],
                "above_frame_share": above_share, "land_share": land_share}


def estimate_attitude(skyline, elements, camera, config: EstimateConfig = EstimateConfig(),
                      init: AttitudeGuess | None = None) -> AttitudeEstimate:
    """Camera attitude from a detected skyline and the DSM's skyline elements (3.2.4).

    Parameters
    ----------
    skyline : DetectedSkyline or (columns, rows[, confidence])
        The skyline found in the image (pixels; rows need not cover every column).
    elements : SkylineElements
        Skyline elements from the camera's position (3.2.1).
    camera : Camera
        The camera model (intrinsics, distortion); its attitude is not used.
    config : EstimateConfig
    init : AttitudeGuess, optional
        Starting roll/pitch, and a yaw to track from (or hold, ``yaw_known``).

    Returns
    -------
    AttitudeEstimate
    """
    return AttitudeEstimator(elements, camera, config).estimate(skyline, init)


def estimate_sequence(skylines, elements, camera, config: EstimateConfig = EstimateConfig(),
                      init: AttitudeGuess | None = None) -> list[AttitudeEstimate]:
    """Estimate a sequence of images from one position: the first frame searches globally
    (unless ``init`` has a yaw), each next one tracks from the previous estimate."""
    estimator = AttitudeEstimator(elements, camera, config)
    results = []
    guess = init
    for skyline in skylines:
        result = estimator.estimate(skyline, guess)
        results.append(result)
        guess = AttitudeGuess.from_estimate(result)
    return results
