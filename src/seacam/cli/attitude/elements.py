"""``seacam attitude skyline-elements``: the DSM elements forming the skyline from a position."""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Optional

import numpy as np
import typer

from seacam.cli import options as opt
from seacam.io import atomic_write_text, check_writable, dumps_json

__all__ = ["register", "MAX_N_LINES"]


#: The most profiles drawn: one every 0.01 deg (the default 2000 is one every 0.18 deg).
MAX_N_LINES = 36_000


def register(app: typer.Typer) -> None:
    @app.command("skyline-elements")
    def skyline_elements_command(
        dsm: Path = opt.dsm_option(),
        position: str = opt.position_option(),
        out: Path = opt.out_option("CSV of the skyline elements (one file).", required=True),
        n_lines: int = opt.number_option(2000, "--n-lines", "Number of profiles (true azimuths).", 1, MAX_N_LINES),
        refraction: float = opt.refraction_option(),
        max_distance_m: Optional[float] = opt.number_option(
            None, "--max-distance-m", "Drawing distance, m (default: to the DSM's edge).", 0.0, 1_000_000.0,
            open_low=True),
        dsm_surface: str = opt.dsm_surface_option(),
        json_out: bool = opt.json_option(),
        force: bool = opt.force_option(),
        plot: Optional[Path] = opt.plot_option("PNG of the skyline profile and map (.png is added if missing)."),
    ) -> None:
        """The DSM elements forming the skyline seen from a position (thesis 3.2.1)."""
        from seacam.terrain import read_dsm
        from seacam.terrain.skyline_elements import SkylineConfig, skyline_elements

        from seacam.attitude.plots import write_elements_plot
        from seacam.attitude.runs import elements_csv

        lat, lon, alt = opt.parse_position(position)
        check_writable(out, force)
        plot = opt.plot_path(plot)
        if plot is not None:
            check_writable(plot, force, "--plot")
        config = SkylineConfig(n_lines=n_lines, refraction=refraction, max_distance_m=max_distance_m)
        grid = read_dsm(dsm, surface=dsm_surface)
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
