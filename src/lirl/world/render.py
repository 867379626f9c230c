"""Pictures of a coverage episode: RGB frames, the final path as PNG, the episode as GIF or MP4."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from PIL import Image, ImageDraw

from lirl.world.config import LidarConfig
from lirl.world.state import World

MAX_SIDE = 800
"""Frames are scaled so their longer side is at most this many pixels."""

UNKNOWN_OBSTACLE = (190, 190, 190)
KNOWN_OBSTACLE = (30, 30, 30)
FREE = (255, 255, 255)
COVERED = (150, 215, 150)
PATH = (30, 90, 200)
ROBOT = (220, 40, 40)
LIDAR = (250, 160, 40)


def _map_image(world: World) -> NDArray[np.uint8]:
    image = np.empty((*world.truth.shape, 3), dtype=np.uint8)
    image[:] = FREE
    image[world.covered != 0] = COVERED
    image[world.truth != 0] = UNKNOWN_OBSTACLE
    image[world.known_obstacle != 0] = KNOWN_OBSTACLE
    return image


def draw_frame(
    world: World,
    path: Sequence[tuple[float, float]],
    lidar: LidarConfig | None = None,
) -> NDArray[np.uint8]:
    """Map (unknown obstacles grey, known black), coverage, path, lidar beams and robot.

    The image's rows run along +y (down), like the grid.
    """
    rows, cols = world.truth.shape
    longest = max(rows, cols)
    zoom = MAX_SIDE / longest if longest > MAX_SIDE else float(MAX_SIDE // longest)
    size = (max(1, round(cols * zoom)), max(1, round(rows * zoom)))
    canvas = Image.fromarray(_map_image(world)).resize(size, Image.Resampling.NEAREST)
    scale = zoom / world.cell_size
    draw = ImageDraw.Draw(canvas)
    x, y, heading = (float(v) for v in world.pose)
    if lidar is not None:
        count = len(world.depths)
        full = lidar.field_of_view >= 2 * math.pi - 1e-9
        spacing = lidar.field_of_view / count if full else lidar.field_of_view / max(count - 1, 1)
        first = heading if full else heading - 0.5 * lidar.field_of_view
        for beam in range(0, count, max(1, count // 32)):
            angle = first + beam * spacing
            depth = float(world.depths[beam])
            end = (x + depth * math.cos(angle), y + depth * math.sin(angle))
            draw.line([(x * scale, y * scale), (end[0] * scale, end[1] * scale)], fill=LIDAR)
    if len(path) > 1:
        draw.line(
            [(px * scale, py * scale) for px, py in path], fill=PATH, width=max(1, round(zoom))
        )
    radius = world.config.robot.radius * scale
    draw.ellipse(
        [x * scale - radius, y * scale - radius, x * scale + radius, y * scale + radius], fill=ROBOT
    )
    nose = (
        x + world.config.robot.radius * math.cos(heading),
        y + world.config.robot.radius * math.sin(heading),
    )
    draw.line([(x * scale, y * scale), (nose[0] * scale, nose[1] * scale)], fill=FREE, width=2)
    return np.asarray(canvas)


def save_path_png(
    world: World,
    path: Sequence[tuple[float, float]],
    filename: str | Path,
    *,
    times: Sequence[float] | None = None,
    facts: EpisodeFacts | None = None,
) -> Path:
    """Write the picture of an episode's path to ``filename`` (:func:`path_figure`); its
    title is also the PNG's ``Title``."""
    filename = Path(filename)
    filename.parent.mkdir(parents=True, exist_ok=True)
    figure = path_figure(world, path, times=times, facts=facts)
    title = " ".join(figure.axes[0].get_title().split())
    figure.savefig(filename, dpi=100, metadata={"Title": title, "Software": "lirl"})
    return filename


@dataclass(frozen=True)
class EpisodeFacts:
    """What a path picture's title tells of its episode; each part is shown when known."""

    agent: str | None = None
    map_name: str | None = None
    coverage_pct: float | None = None
    minutes: float | None = None
    collisions: int | None = None

    def title(self) -> str:
        """``agent on map`` over ``coverage 93.1 % in 45.2 min, 2 collisions``."""
        who = " on ".join(part for part in (self.agent, self.map_name) if part)
        facts = []
        if self.coverage_pct is not None:
            facts.append(f"coverage {self.coverage_pct:.1f} %")
        if self.minutes is not None:
            facts.append(f"in {self.minutes:.1f} min" if facts else f"{self.minutes:.1f} min")
        how = " ".join(facts)
        if self.collisions is not None:
            plural = "" if self.collisions == 1 else "s"
            how += f"{', ' if how else ''}{self.collisions} collision{plural}"
        return "\n".join(part for part in (who, how) if part)


MAX_PATH_SEGMENTS = 50_000
"""A longer path is drawn through every k-th point (a figure shows no more anyway)."""


def _rgb(colour: tuple[int, int, int]) -> tuple[float, float, float]:
    """An 8-bit RGB colour as Matplotlib's 0..1 floats."""
    red, green, blue = colour
    return red / 255, green / 255, blue / 255


def scale_bar_length(width_m: float) -> float:
    """A round length (1, 2 or 5 × 10^k m) near a fifth of ``width_m``."""
    target = max(width_m / 5.0, 1e-9)
    power = 10.0 ** math.floor(math.log10(target))
    return max(step * power for step in (1.0, 2.0, 5.0) if step * power <= target)


def path_figure(
    world: World,
    path: Sequence[tuple[float, float]],
    *,
    times: Sequence[float] | None = None,
    facts: EpisodeFacts | None = None,
) -> Any:
    """The map (unknown obstacles grey, seen ones black, coverage green) in metres, the
    path coloured by simulated time (``times``, seconds, one per point; else by step),
    start and end markers, a legend, a scale bar and a title of the facts given."""
    from matplotlib.collections import LineCollection
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar

    rows, cols = world.truth.shape
    width, height = cols * world.cell_size, rows * world.cell_size
    image = Image.fromarray(_map_image(world))
    longest = max(rows, cols)
    if longest > MAX_SIDE:  # a figure shows no more; nearest keeps walls crisp
        size = (max(1, round(cols * MAX_SIDE / longest)), max(1, round(rows * MAX_SIDE / longest)))
        image = image.resize(size, Image.Resampling.NEAREST)
    side = 7.0
    aspect = height / width
    # The colour bar takes about 1.3 in of the width; title, labels and legend 1.9 in of the height.
    figure = Figure(
        figsize=(side, min(max((side - 1.3) * aspect, 2.5), 12.0) + 1.9), layout="constrained"
    )
    ax = figure.add_subplot()
    ax.imshow(np.asarray(image), extent=(0.0, width, height, 0.0), interpolation="nearest")
    ax.set_xlim(0.0, width)
    ax.set_ylim(height, 0.0)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    points = np.asarray(path, dtype=np.float64).reshape(-1, 2)
    handles: list[Any] = [
        Patch(facecolor=_rgb(COVERED), label="covered"),
        Patch(facecolor=_rgb(FREE), edgecolor="0.6", label="not covered"),
        Patch(facecolor=_rgb(KNOWN_OBSTACLE), label="obstacle, seen"),
        Patch(facecolor=_rgb(UNKNOWN_OBSTACLE), label="obstacle, not seen"),
    ]
    if len(points) > 1:
        clock = (
            np.asarray(times, dtype=np.float64) / 60.0
            if times is not None and len(times) == len(points)
            else np.arange(len(points), dtype=np.float64)
        )
        every = max(1, math.ceil((len(points) - 1) / MAX_PATH_SEGMENTS))
        kept = np.unique(np.r_[np.arange(0, len(points), every), len(points) - 1])
        line, moment = points[kept], clock[kept]
        segments = np.stack([line[:-1], line[1:]], axis=1)
        trail = LineCollection(list(segments), cmap="plasma", linewidths=1.6)
        trail.set_array(moment[1:])  # a segment has the colour of the time it ends at
        trail.set_clim(float(moment[0]), float(max(moment[-1], moment[0] + 1e-9)))
        ax.add_collection(trail)
        bar = figure.colorbar(trail, ax=ax, fraction=0.04, pad=0.01)
        bar.set_label("simulated time (min)" if times is not None else "step")
        handles.append(Line2D([], [], color="#b12a90", lw=1.6, label="path (colour: time)"))
    if len(points):
        ax.plot(*points[0], "o", ms=9, mfc="#2ca02c", mec="black", ls="none")
        ax.plot(*points[-1], "X", ms=11, mfc="#d62728", mec="black", ls="none")
        handles += [
            Line2D([], [], marker="o", ms=9, mfc="#2ca02c", mec="black", ls="none", label="start"),
            Line2D([], [], marker="X", ms=11, mfc="#d62728", mec="black", ls="none", label="end"),
        ]
    length = scale_bar_length(width)
    ax.add_artist(
        AnchoredSizeBar(
            ax.transData,
            length,
            f"{length:g} m",
            "lower left",
            pad=0.4,
            borderpad=0.6,
            size_vertical=height / 150.0,
            frameon=True,
        )
    )
    ax.legend(
        handles=handles,
        loc="upper center",
        bbox_to_anchor=(0.5, -0.08),
        ncol=4,
        fontsize=8,
        frameon=False,
    )
    title = (facts or EpisodeFacts()).title()
    if title:
        ax.set_title(title, fontsize=10)
    return figure


def save_video(frames: Sequence[NDArray[np.uint8]], filename: str | Path, fps: int = 10) -> Path:
    """Write frames as an animated GIF (``.gif``) or an MP4 (``.mp4``, through imageio-ffmpeg)."""
    filename = Path(filename)
    if not frames:
        raise ValueError("no frames to write")
    filename.parent.mkdir(parents=True, exist_ok=True)
    suffix = filename.suffix.lower()
    if suffix == ".gif":
        images = [Image.fromarray(frame) for frame in frames]
        images[0].save(
            filename, save_all=True, append_images=images[1:], duration=round(1000 / fps), loop=0
        )
    elif suffix == ".mp4":
        import imageio.v2 as imageio

        # H.264 in yuv420p needs even sides; ffmpeg otherwise writes an empty file.
        with imageio.get_writer(filename, fps=fps, macro_block_size=1) as writer:
            for frame in frames:
                writer.append_data(_even_sides(frame))  # type: ignore[attr-defined]
        if filename.stat().st_size == 0:
            raise ValueError(f"ffmpeg wrote nothing to {filename}")
    else:
        raise ValueError(f"video file must end in .gif or .mp4, got {str(filename)!r}")
    return filename


def _even_sides(frame: NDArray[np.uint8]) -> NDArray[np.uint8]:
    """``frame`` with its last row and column repeated where its height or width is odd."""
    rows, cols = frame.shape[:2]
    pad = ((0, rows % 2), (0, cols % 2)) + ((0, 0),) * (frame.ndim - 2)
    return np.pad(frame, pad, mode="edge") if rows % 2 or cols % 2 else frame
