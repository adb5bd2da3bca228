"""The estimator's joint refinement (thesis 3.2.4, beyond the grid): roll, pitch and yaw by
robust least squares on the skyline residuals of the synthetic points in the image.

Minimises sum_i w_i c^2 log(1 + (z_i / c)^2) (the Cauchy loss, c = max(``robust_scale_px``,
``robust_scale_sigmas`` robust sigmas of the starting z)) over the standardised residuals
z_i = s_i r_i, r_i = v_detected(u_i) - v_i, s_i = sigma_median / sigma_i (sigma_i the
point's expected error, :class:`~seacam.attitude.estimator.types.EstimateConfig`; relative
to the median point, so z stays in pixels of a typical point), w_i the detected column's
confidence, by iteratively reweighted Gauss-Newton with a Levenberg safeguard; residuals
and Jacobian come from one numba kernel (:func:`seacam.attitude.estimator.yaw_search.residual_jacobian`). Used by
:class:`seacam.attitude.estimator.estimate.AttitudeEstimator` through :class:`RefinementMixin`.
"""

from __future__ import annotations

import numpy as np

from seacam.attitude.estimator.yaw_search import project_w, residual_jacobian
from seacam.geometry.projection import trusted_r2

__all__ = ["RefinementMixin"]


class RefinementMixin:
    """Refinement methods; the host provides ``prepared``, ``element_scale`` (s_i per
    prepared element), ``intrinsics``, ``distortion``, ``config``, ``clip_px`` and
    ``half_window_rad``."""

    def _selection(self, table, x):
        """(w (1, m, 3) directions of the elements in the image, their indices in prepared)."""
        yaw, pitch, roll = x
        idx, mask = self.prepared.windows(np.array([yaw]), self.half_window_rad(pitch, roll, 0.0))
        index = idx[0][mask[0]]
        w = self.prepared.w[index][None]
        u, v, front = project_w(w, [yaw], [pitch], [roll], self.intrinsics, self.distortion)
        rows, weights, _ = table.lookup(np.where(front, u, np.nan))
        keep = (front & np.isfinite(rows) & (v >= -0.5) & (v <= self.intrinsics.height - 0.5))[0]
        if np.count_nonzero(keep & (weights[0] > 0)) >= self.config.min_points:
            keep &= weights[0] > 0
        return w[:, keep], index[keep]

    def _residuals(self, table, w, x):
        u, v, front = project_w(w, [x[0]], [x[1]], [x[2]], self.intrinsics, self.distortion)
        rows, weights, slopes = table.lookup(np.where(front, u, np.nan))
        return u[0], v[0], rows[0], weights[0], slopes[0]

    def _irls(self, table, w, weights, point_scale, x, free, max_iterations: int = 30) -> np.ndarray:
        """Minimise sum_i weight_i c^2 log(1 + (z_i / c)^2), z_i = point_scale_i r_i, over the free
        angles (the Cauchy loss, c = max(``robust_scale_px``, ``robust_scale_sigmas`` x the
        starting z's robust sigma)) by iteratively reweighted Gauss-Newton with a
        Levenberg safeguard; r_i = v_detected(u_i) - v_i. Returns the free angles."""
        p = x.copy()
        points = np.ascontiguousarray(w[0])
        r2_max = trusted_r2(self.intrinsics, self.distortion)

        def standardised(point):
            r, jac, good = residual_jacobian(points, point, free, table, self.intrinsics, self.distortion,
                                             r2_max=r2_max)
            return r * point_scale, jac * point_scale[:, None], good

        # The loss's scale follows the residuals' robust spread at the start (a coarse DSM
        # leaves several pixels): a fixed pixel-level scale would fit a few lucky points.
        r0, _, good0 = standardised(p)
        spread = 1.4826 * float(np.median(np.abs(r0[good0]))) if good0.any() else 0.0
        c2 = max(self.config.robust_scale_px, self.config.robust_scale_sigmas * spread) ** 2

        def evaluate(point):
            r, jac, good = standardised(point)
            loss = float(np.sum(weights * good * c2 * np.log1p(r * r / c2)))
            return r, jac, good, loss

        r, jac, good, loss = evaluate(p)
        damping = 1e-6
        for _ in range(max_iterations):
            weight = weights * good / (1.0 + r * r / c2)
            jw = jac * weight[:, None]
            normal = jac.T @ jw
            gradient = jw.T @ r
            scale = np.maximum(np.diag(normal), 1e-12)
            while True:
                try:
                    delta = np.linalg.solve(normal + damping * np.diag(scale), -gradient)
                except np.linalg.LinAlgError:
                    delta = np.zeros(len(gradient))
                trial = p.copy()
                trial[free] += delta
                r_t, jac_t, good_t, loss_t = evaluate(trial)
                if loss_t <= loss or damping > 1e6:
                    break
                damping *= 10.0
            if loss_t > loss:
                break
            p, r, jac, good, loss = trial, r_t, jac_t, good_t, loss_t
            damping = max(damping / 10.0, 1e-9)
            if np.max(np.abs(delta)) < 2e-7:  # 0.003 px on a 45 mm lens, 1e-5 deg
                break
        return p[free]

    def refine(self, table, yaw, pitch, roll, fix_yaw: bool):
        """Joint least squares of (yaw, pitch, roll) (or (pitch, roll)) on the residuals.

        Returns ((yaw, pitch, roll) radians, mean |residual| px, number of points).
        """
        x = np.array([yaw, pitch, roll], dtype=np.float64)
        free = np.array([not fix_yaw, True, True])
        w, index = self._selection(table, x)
        for _ in range(3):
            if w.shape[1] < self.config.min_points:
                break
            _, _, _, weights, _ = self._residuals(table, w, x)
            weights = np.maximum(weights, 0.0)
            if not np.any(weights > 0):
                weights = np.ones_like(weights)
            # relative to the median point: z keeps pixel units, so the loss's pixel floor
            # (robust_scale_px) keeps its meaning however large the DSM's term is
            point_scale = self.element_scale[index]
            point_scale = point_scale / np.median(point_scale)
            x[free] = self._irls(table, w, weights, point_scale, x, free)
            again, index = self._selection(table, x)
            same = again.shape == w.shape and np.array_equal(again, w)
            w = again
            if same:  # the points in the image did not change: done
                break
        _, v, rows, _, _ = self._residuals(table, w, x)
        good = np.isfinite(rows)
        residual = float(np.mean(np.abs(rows[good] - v[good]))) if good.any() else float("nan")
        return x, residual, int(good.sum())

