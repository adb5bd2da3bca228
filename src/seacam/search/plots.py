"""Pictures of a search: the grid with rewards, visited cells and tracks; POS versus time;
an animation (GIF or HTML) of a mission. Axes are east/north kilometres from the datum."""

from __future__ import annotations

import io
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from seacam.search.export import write_bytes, write_text  # noqa: E402

__all__ = ["map_figure", "pos_figure", "save_figure", "animation_bytes"]

COLOURS = ("tab:red", "tab:cyan", "tab:orange", "tab:pink", "tab:olive", "tab:purple")


def _extent_km(grid):
    n0, e0 = grid.origin_ne
    n1, e1 = n0 + grid.size_m[0], e0 + grid.size_m[1]
    return [e0 / 1000, e1 / 1000, n0 / 1000, n1 / 1000]


def map_figure(grid, result=None, title: str = "", planned: bool = True):
    """Rewards (POC) of the grid, the cells ``result`` visited (hatched) and its tracks."""
    fig, ax = plt.subplots(figsize=(6.4, 5.6), dpi=100)
    image = ax.imshow(grid.rewards * 100.0, origin="lower", extent=_extent_km(grid),
                      cmap="viridis", interpolation="nearest")
    fig.colorbar(image, ax=ax, label="POC per cell (%)", shrink=0.85)
    if result is not None:
        ax.contourf(result.visited.astype(float), levels=[0.5, 1.5], origin="lower",
                    extent=_extent_km(grid), colors="none", hatches=["///"])
        ax.contour(result.visited.astype(float), levels=[0.5], origin="lower",
                   extent=_extent_km(grid), colors="white", linewidths=0.8)
        for uav, track in enumerate(result.tracks):
            colour = COLOURS[uav % len(COLOURS)]
            ax.plot(track[:, 1] / 1000, track[:, 0] / 1000, color=colour, lw=1.2,
                    label=f"UAV {uav}")
            ax.plot(track[0, 1] / 1000, track[0, 0] / 1000, "o", color=colour, ms=4)
        if planned and result.plans:
            t0, uav, path = result.plans[-1]
            ax.plot(path[:, 1] / 1000, path[:, 0] / 1000, "--", color="white", lw=1)
        ax.legend(loc="upper left", fontsize=8)
    ax.plot(0, 0, "x", color="black", ms=8)
    ax.set_xlabel("east of datum (km)")
    ax.set_ylabel("north of datum (km)")
    ax.set_title(title or "search grid")
    ax.set_aspect("equal")
    fig.tight_layout()
    return fig


def pos_figure(curves: dict[str, list], minutes: float, title: str = ""):
    """Mean POS versus mission time per label (thin lines: single runs); a run that
    stopped early is drawn up to where it stopped."""
    times = np.linspace(0.0, minutes, 241)

    def pos_at_min(result, t):
        if t > result.mission_min[-1] + 1e-9:
            return np.nan
        index = np.searchsorted(result.mission_min, t, side="right") - 1
        return float(result.pos[max(index, 0)])

    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=100)
    for k, (label, results) in enumerate(curves.items()):
        colour = f"C{k}"
        values = np.array([[pos_at_min(r, t) for t in times] for r in results])
        for row in values:
            ax.plot(times, row, color=colour, lw=0.5, alpha=0.4)
        ax.plot(times, values.mean(axis=0), color=colour, lw=2, label=f"{label} (n={len(results)})")
    ax.axhline(0.5, color="grey", ls=":", lw=1)
    ax.set_xlabel("mission time (min, from the first reward)")
    ax.set_ylabel("probability of success (POS)")
    ax.set_xlim(0, minutes)
    ax.set_ylim(0, 1)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(title or "POS versus time")
    fig.tight_layout()
    return fig


def save_figure(fig, path: Path, force: bool = False) -> Path:
    """Save a figure as PNG atomically; never overwrites without ``force``."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    plt.close(fig)
    return write_bytes(Path(path), buffer.getvalue(), force)


def animation_bytes(grid, result, path: Path, force: bool = False, frame_s: float = 10.0,
                    max_frames: int = 120) -> Path:
    """Animate a mission (tracks growing over the reward map) as ``.gif`` or ``.html``."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    path = Path(path)
    times = result.times_s
    step = max(1, int(round(frame_s / max(times[1] - times[0], 1e-6))))
    frames = list(range(0, len(times), step))
    if len(frames) > max_frames:
        frames = frames[:: -(-len(frames) // max_frames)]
    fig, ax = plt.subplots(figsize=(4.8, 4.8), dpi=80)
    ax.imshow(grid.rewards, origin="lower", extent=_extent_km(grid), cmap="viridis")
    lines = [ax.plot([], [], color=COLOURS[u % len(COLOURS)], lw=1.2)[0]
             for u in range(len(result.tracks))]
    heads = [ax.plot([], [], "o", color=COLOURS[u % len(COLOURS)], ms=4)[0]
             for u in range(len(result.tracks))]
    text = ax.set_title("")
    ax.set_xlim(min(_extent_km(grid)[0], result.tracks[:, :, 1].min() / 1000) - 0.2,
                max(_extent_km(grid)[1], result.tracks[:, :, 1].max() / 1000) + 0.2)
    ax.set_ylim(min(_extent_km(grid)[2], result.tracks[:, :, 0].min() / 1000) - 0.2,
                max(_extent_km(grid)[3], result.tracks[:, :, 0].max() / 1000) + 0.2)
    ax.set_aspect("equal")

    def draw(index):
        for uav, (line, head) in enumerate(zip(lines, heads)):
            track = result.tracks[uav, : index + 1]
            line.set_data(track[:, 1] / 1000, track[:, 0] / 1000)
            head.set_data([track[-1, 1] / 1000], [track[-1, 0] / 1000])
        minutes = (times[index] - result.t_first_s) / 60.0
        text.set_text(f"t = {minutes:5.1f} min   POS = {result.pos[index]:.2f}")
        return [*lines, *heads, text]

    anim = FuncAnimation(fig, draw, frames=frames, blit=False)
    if path.suffix.lower() == ".html":
        html = anim.to_jshtml(fps=10)
        plt.close(fig)
        return write_text(path, html, force)
    if path.suffix.lower() != ".gif":
        plt.close(fig)
        from seacam.errors import BadInputError

        raise BadInputError("animation", f"must end in .gif or .html, got {path.name}")
    import tempfile

    with tempfile.TemporaryDirectory() as folder:
        temp = Path(folder) / "mission.gif"
        anim.save(temp, writer=PillowWriter(fps=10))
        plt.close(fig)
        return write_bytes(path, temp.read_bytes(), force)
