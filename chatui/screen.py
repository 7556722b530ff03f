"""The chat's screen, after the paper's Figure 3, drawn with rich: the labels the robot knows on
the left, a grid map of the world with the robot in the centre, the dialogue and the object's
images on the right (half-block thumbnails of the RGB view and of the colourised surface
normals when the terminal has colour; the image's path always).

Pure rendering: :func:`render` takes a :class:`Scene` (plain data the chat keeps) and returns a
rich renderable; nothing here decides anything about the dialogue.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from rich.color import Color
from rich.console import Group, RenderableType
from rich.panel import Panel
from rich.style import Style
from rich.table import Table
from rich.text import Text

__all__ = ["MAP_STATES", "Scene", "half_blocks", "normals_image", "render"]

#: Map cell states: glyph, style, legend.
MAP_STATES = {
    "unseen": ("·", "grey50", "not yet discovered"),
    "recognised": ("●", "bold green", "recognised"),
    "taught": ("○", "yellow", "taught by you"),
    "unsettled": ("?", "red", "met, label never settled"),
    "target": ("R", "bold black on bright_cyan", "the robot, at its current target"),
}


@dataclass
class Scene:
    """What the screen shows; the chat updates it as the session goes."""

    status: str = ""
    labels: dict[str, int] = field(default_factory=dict)  # label -> lessons
    order: Sequence[str] = ()
    cells: dict[str, str] = field(default_factory=dict)  # object -> MAP_STATES key
    current: str | None = None
    transcript: list[tuple[str, str]] = field(default_factory=list)  # (speaker, text)
    view: Any = None  # the RGBDView shown
    path: str = ""
    note: str = ""
    hint: str = "answer in your own words · empty line: next object once I am done · /help"


def half_blocks(image: np.ndarray, width: int) -> Text:
    """An RGB image (H, W, 3) uint8 as truecolor half blocks: one character per two pixels stacked."""
    import cv2

    h, w = image.shape[:2]
    height = max(2, int(round(h * width / w)))
    height += height % 2
    small = cv2.resize(image, (width, height), interpolation=cv2.INTER_AREA)
    text = Text(no_wrap=True, overflow="crop")
    for y in range(0, height, 2):
        for x in range(width):
            top, bottom = small[y, x], small[y + 1, x]
            text.append("▀", Style(color=Color.from_rgb(*map(int, top)), bgcolor=Color.from_rgb(*map(int, bottom))))
        if y + 2 < height:
            text.append("\n")
    return text


def normals_image(view: Any) -> np.ndarray | None:
    """The view's depth as colourised surface normals (the CNN's depth input, before resizing)."""
    if view is None or getattr(view, "depth", None) is None:
        return None
    from vision.preprocess import NEUTRAL, colourise_normals, depth_to_normals

    image = colourise_normals(depth_to_normals(view.depth, view.camera, blur=7, name=view.name))
    if view.mask is not None and view.mask.any():
        image = np.where(view.mask[..., None], image, np.uint8(NEUTRAL))
    return image


def _map(scene: Scene, columns: int) -> Text:
    text = Text(no_wrap=True)
    for i, name in enumerate(scene.order):
        state = "target" if name == scene.current else scene.cells.get(name, "unseen")
        glyph, style, _ = MAP_STATES[state]
        text.append(glyph, style)
        text.append(" " if (i + 1) % columns else "\n")
    text.rstrip()
    legend = Text()
    for state in ("target", "recognised", "taught", "unsettled", "unseen"):
        glyph, style, words = MAP_STATES[state]
        legend.append("\n")
        legend.append(glyph, style)
        legend.append(f" {words}")
    counts = Text(f"\n{sum(s != 'unseen' for s in scene.cells.values())} of {len(scene.order)} met", "dim")
    return Text.assemble(text, "\n", legend, counts)


def render(scene: Scene, colour: bool = True, width: int = 120) -> RenderableType:
    """The whole screen for ``scene`` (``colour``: draw the thumbnails)."""
    labels = Text()
    for label, lessons in sorted(scene.labels.items()):
        labels.append(f"{label}", "bold")
        labels.append(f"  {lessons}\n" if lessons > 1 else "\n", "dim")
    if not scene.labels:
        labels.append("none yet\nteach me!", "dim")
    columns = max(8, min(20, int(np.ceil(np.sqrt(max(1, len(scene.order)) * 2)))))
    world = _map(scene, columns)

    dialogue = Text()
    for speaker, words in scene.transcript[-14:]:
        if speaker == "L":
            dialogue.append("L: ", "bold cyan")
            dialogue.append(words + "\n")
        elif speaker == "T":
            dialogue.append("T: ", "bold yellow")
            dialogue.append(words + "\n")
        else:
            dialogue.append(words + "\n", "dim italic")
    dialogue.rstrip()
    parts: list[RenderableType] = [dialogue]
    if scene.view is not None and colour:
        thumbs = Table.grid(padding=(0, 2))
        images = [("RGB", scene.view.rgb), ("normals", normals_image(scene.view))]
        images = [(t, im) for t, im in images if im is not None]
        for title, _ in images:
            thumbs.add_column(header=title)
        thumbs.add_row(*[half_blocks(im, 22) for _, im in images])
        thumbs.add_row(*[Text(t, "dim") for t, _ in images])
        parts += [Text(""), thumbs]
    if scene.path:
        parts.append(Text(scene.path, "dim", overflow="fold"))
    if scene.note:
        parts.append(Text(scene.note, "italic"))

    grid = Table.grid(expand=True, padding=(0, 1))
    grid.add_column(width=22, no_wrap=True)
    grid.add_column(width=max(2 * columns + 4, 34), no_wrap=True)
    grid.add_column(ratio=1)
    grid.add_row(Panel(labels, title="labels I know", border_style="green"),
                 Panel(world, title="the world", border_style="blue"),
                 Panel(Group(*parts), title=scene.current or "dialogue", border_style="cyan"))
    return Group(Text(scene.status, "bold"), grid, Text(scene.hint, "dim"))
