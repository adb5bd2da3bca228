"""``seacam attitude skyline-elements``: the DSM elements forming the skyline from a position."""

from __future__ import annotations

import io
import math
import time
from pathlib import Path
from typing import Optional

import numpy as np
import typer

from seacam.cli.options import DSM_SURFACE_HELP, dsm_surface_choice, parse_numbers
from seacam.io import atomic_write_bytes, atomic_write_text, check_writable, csv_text, dumps_json
from seacam.geometry import DEFAULT_REFRACTION
from seacam.validate import in_range, positive

__all__ = ["register", "elements_csv", "write_elements_plot"]

CSV_HEADER = ["azimuth_deg", "elevation_deg", "distance_m", "height_m", "lat_deg", "lon_deg",
              "is_sea_horizon"]


def elements_csv(elements) -> str:
    """CSV text of skyline elements, one row per azimuth (columns ``CSV_HEADER``)."""
    rows = zip(np.degrees(elements.azimuth_rad), np.degrees(elements.elevation_rad),
               elements.ground_distance_m, elements.height_m, elements.element_lat_deg,
               elements.element_lon_deg, elements.is_sea_horizon.astype(int))
    return csv_text(CSV_HEADER, rows)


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


def register(app: typer.Typer) -> None:
    @app.command("skyline-elements")
    def skyline_elements_command(
        dsm: Path = typer.Option(..., "--dsm", help="DSM: GeoTIFF (any CRS) or SRTM .hgt tile."),
        position: str = typer.Option(..., "--position", help="Camera LAT,LON,ALT (deg, deg, m above the sea)."),
        out: Path = typer.Option(..., "--out", help="CSV of the skyline elements."),
        n_lines: int = typer.Option(2000, "--n-lines", help="Number of profiles (true azimuths)."),
        refraction: float = typer.Option(DEFAULT_REFRACTION, "--refraction", help="Refraction coefficient k."),
        max_distance_m: Optional[float] = typer.Option(None, "--max-distance-m", help="Drawing distance."),
        dsm_surface: str = typer.Option("auto", "--dsm-surface", help=DSM_SURFACE_HELP),
        json_out: bool = typer.Option(False, "--json", help="Print a JSON summary on stdout."),
        force: bool = typer.Option(False, "--force", help="Overwrite existing outputs."),
        plot: Optional[Path] = typer.Option(None, "--plot", help="PNG of the skyline profile and map."),
    ) -> None:
        """The DSM elements forming the skyline seen from a position (thesis 3.2.1)."""
        from seacam.terrain import read_dsm
        from seacam.terrain.skyline_elements import SkylineConfig, skyline_elements

        lat, lon, alt = parse_numbers("--position", position, 3)
        in_range("--position latitude", lat, -90.0, 90.0)
        in_range("--position longitude", lon, -180.0, 360.0)
        positive("--position altitude", alt)
        check_writable(out, force)
        if plot is not None:
            check_writable(plot, force, "--plot")
        config = SkylineConfig(n_lines=n_lines, refraction=refraction, max_distance_m=max_distance_m)
        grid = read_dsm(dsm, surface=dsm_surface_choice(dsm_surface))
        start = time.perf_counter()
        elements = skyline_elements(grid, lat, lon, alt, config)
        seconds = time.perf_counter() - start
        atomic_write_text(out, elements_csv(elements))
        if plot is not None:
            write_elements_plot(plot, grid, elements)
        land = ~elements.is_sea_horizon
        summary = {
            "out": str(out), "dsm": str(dsm), "dsm_crs": grid.crs.to_string(),
            "dsm_shape": list(grid.shape), "dsm_cell_m": grid.cell_size_m, "dsm_surface": grid.surface,
            "lat_deg": lat, "lon_deg": lon, "alt_m": alt, "n_lines": n_lines,
            "refraction": refraction, "max_distance_m": max_distance_m,
            "n_sea_horizon": int(elements.is_sea_horizon.sum()),
            "elevation_min_deg": float(np.degrees(elements.elevation_rad.min())),
            "elevation_max_deg": float(np.degrees(elements.elevation_rad.max())),
            "nearest_element_m": float(elements.ground_distance_m[land].min()) if land.any() else None,
            "farthest_element_m": float(elements.ground_distance_m[land].max()) if land.any() else None,
            "horizon_dip_deg": math.degrees(elements.horizon_dip_rad),
            "seconds": seconds, "plot": str(plot) if plot else None,
        }
        if json_out:
            typer.echo(dumps_json(summary))
        else:
            typer.echo(
                f"{n_lines} skyline elements -> {out} ({summary['n_sea_horizon']} sea horizon); "
                f"elevation {summary['elevation_min_deg']:.3f} .. {summary['elevation_max_deg']:.3f} deg; "
                f"{seconds * 1e3:.0f} ms")
