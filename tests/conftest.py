"""Shared test fixtures: the real data (found through seacam.io.data.data_dir), seeded generators,
closed-form ring DSMs.

Without the real data the tests that need it skip, and the session ends with one line saying
how many and how to get it; with ``SEACAM_REQUIRE_DATA=1`` (as ``.ci/run`` sets) they fail.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest

from seacam.io.data import DATA_ENV, data_dir

REQUIRE_ENV = "SEACAM_REQUIRE_DATA"
MISSING = "real data missing"
HOW_TO_GET_IT = (f"set {DATA_ENV} to the folder with dem/, holmenkollen/, ir-horizon/, hit-uav/ "
                 "(see README)")


def require_real_data(*parts: str) -> Path:
    """The path ``data_dir()/parts...``; skips the test when it is missing (fails when
    ``SEACAM_REQUIRE_DATA`` is set)."""
    path = data_dir().joinpath(*parts)
    if not path.exists():
        message = f"{MISSING}: {path} ({HOW_TO_GET_IT})"
        if os.environ.get(REQUIRE_ENV, "") not in ("", "0"):
            pytest.fail(f"{message}; {REQUIRE_ENV} is set, so it may not be skipped", pytrace=False)
        pytest.skip(message)
    return path


@pytest.fixture(scope="session")
def real_data() -> Callable[..., Path]:
    """``real_data("dem", "N69E018.hgt")``: a file or folder of the real data, or a skip."""
    return require_real_data


def pytest_terminal_summary(terminalreporter):
    """One line naming the tests skipped for want of the real data."""
    skipped = [report for report in terminalreporter.stats.get("skipped", [])
               if MISSING in str(getattr(report, "longrepr", ""))]
    if skipped:
        terminalreporter.write_line(
            f"{len(skipped)} tests skipped, {MISSING}: {HOW_TO_GET_IT}; "
            f"{REQUIRE_ENV}=1 makes them fail", yellow=True)


@pytest.fixture(scope="session")
def dask_scheduler() -> Iterator[str]:
    """The address of one two-worker local Dask cluster (single-thread worker processes, as
    ``--workers 2`` starts) shared by the capabilities' ``--scheduler`` tests: starting a
    cluster costs tens of seconds in a fresh clone (each worker imports seacam and loads its
    compiled kernels), so the session pays it once. ``--workers N`` itself is tested in
    tests/io/test_batch.py. The cluster lives until the session ends, so its idle cost
    counts: distributed's stack profiler (every 10 ms) off and its event-loop, system and
    memory monitors at 1 s instead of 20-500 ms take a worker's idle CPU from ~7.5 % to
    ~1 % of a core (measured on the 2-core machine), time the other tests get back."""
    import logging

    import dask
    from distributed import LocalCluster

    quiet = {"distributed.worker.profile.enabled": False, "distributed.admin.tick.interval": "1s",
             "distributed.admin.system-monitor.interval": "1s",
             "distributed.worker.memory.monitor-interval": "1s"}
    with dask.config.set(quiet), LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                              dashboard_address=None, silence_logs=logging.ERROR) as cluster:
        yield cluster.scheduler_address


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261213)

from hypothesis import settings  # noqa: E402

# Seed every random thing: hypothesis draws the same examples on every run and machine.
settings.register_profile("seacam", derandomize=True, deadline=None)
settings.load_profile("seacam")


@pytest.fixture(scope="session")
def ring_dsm() -> Callable[..., object]:
    """Builder of a closed-form terrain: ``ring_dsm(lat, lon, ridge_m, half_extent_m, cell_m,
    floor_m)`` is a bilinear DSM (UTM 32N, cells of ``cell_m``, a node at the centre) whose
    height at geodesic distance r and azimuth theta from (lat, lon) is ``ridge_m(r, theta)``
    (metres, radians), heights below ``floor_m`` set to sea (0)."""
    import affine
    import pyproj

    from seacam.terrain import Dsm

    def build(lat: float, lon: float, ridge_m, half_extent_m: float, cell_m: float, floor_m: float):
        crs = pyproj.CRS.from_epsg(25832)
        to_grid = pyproj.Transformer.from_crs("EPSG:4326", crs, always_xy=True)
        to_geo = pyproj.Transformer.from_crs(crs, "EPSG:4326", always_xy=True)
        x0, y0 = to_grid.transform(lon, lat)
        half = int(half_extent_m / cell_m)
        n = 2 * half + 1
        # node (i, j) centre at (x0 + (j - half) cell, y0 - (i - half) cell): the centre on a node
        transform = affine.Affine(cell_m, 0.0, x0 - (half + 0.5) * cell_m, 0.0, -cell_m, y0 + (half + 0.5) * cell_m)
        jj, ii = np.meshgrid(np.arange(n), np.arange(n))
        glon, glat = to_geo.transform((x0 + (jj - half) * cell_m).ravel(), (y0 - (ii - half) * cell_m).ravel())
        azimuth_deg, _, distance_m = pyproj.Geod(ellps="WGS84").inv(np.full(glon.size, lon), np.full(glon.size, lat),
                                                                    glon, glat)
        heights = ridge_m(distance_m, np.radians(azimuth_deg)).reshape(n, n)
        heights[heights < floor_m] = 0.0
        return Dsm(heights.astype(np.float32), transform, crs, "closed-form ring", surface="bilinear")

    return build
