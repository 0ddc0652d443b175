"""Colours and figure defaults shared by every fctl figure and render.

Colours are pure data (hex strings and RGB tuples), so ``fctl.render`` can colour its PyBullet
bodies like the plots without importing matplotlib. A robot keeps its colour in every figure of
every run (it depends only on the robot id); a mode keeps its colour in every figure of a run
(it depends on the mode's place in the automaton, which ``scene.json`` records).

Typical use::

    colour = robot_colour(2)                 # "#ff7f0e" in trajectory, errors and modes plots
    colours = mode_colours(run.mode_names)   # {"parallel": "#66c2a5", "serial": "#fc8d62"}
"""

from __future__ import annotations

import zlib
from collections.abc import Iterable, Mapping
from typing import Final

# Tableau 10: distinct on screen and in print, and still distinguishable by most colour-blind
# readers when paired with line styles; robot R1 (the leader) gets the first colour.
ROBOT_PALETTE: tuple[str, ...] = (
    "#1f77b4",
    "#ff7f0e",
    "#2ca02c",
    "#d62728",
    "#9467bd",
    "#8c564b",
    "#e377c2",
    "#7f7f7f",
    "#bcbd22",
    "#17becf",
)

# ColorBrewer Set2: pastel, so mode shading under a robot-coloured path never hides the path,
# and different in hue family from ROBOT_PALETTE so a mode band is not read as a robot.
MODE_PALETTE: tuple[str, ...] = (
    "#66c2a5",
    "#fc8d62",
    "#8da0cb",
    "#e78ac3",
    "#a6d854",
    "#ffd92f",
    "#e5c494",
    "#b3b3b3",
)

# Up to this many robots a figure gives each robot its own colour, curve and legend row (the
# paper's teams have 3 to 9); a bigger team is drawn as a swarm (fctl.plot.swarm): leaders and
# followers, modes, percentile bands and a bounded number of points, whatever its size.
LEGEND_ROBOTS = 12
# A swarm's leaders stand out from the mode-coloured followers; its follower poses stay quiet.
LEADER_COLOUR = "#212121"
FOLLOWER_COLOUR = "#1f77b4"
FOLLOWER_POSE_COLOUR = "#616161"

OBSTACLE_FACE = "#9e9e9e"
OBSTACLE_EDGE = "#424242"
SWITCH_MARKER = "D"
BOUNDS_COLOUR = "#616161"
BOUNDS_STYLE: Final = "--"

# Sizes chosen for a single-column figure in a two-column paper (3.5 in) up to a slide;
# fonts stay readable at 100 % zoom of a 150 dpi PNG.
DEFAULT_SIZE: tuple[float, float] = (6.4, 4.8)
DEFAULT_DPI = 150

RC_PARAMS: Mapping[str, object] = {
    "font.size": 9.0,
    "axes.titlesize": 10.0,
    "axes.labelsize": 9.0,
    "legend.fontsize": 8.0,
    "xtick.labelsize": 8.0,
    "ytick.labelsize": 8.0,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.5,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "lines.linewidth": 1.2,
    "savefig.dpi": DEFAULT_DPI,
    # Keep text as text in SVG/PDF so figures stay editable and searchable.
    "svg.fonttype": "none",
    "pdf.fonttype": 42,
}


def robot_colour(robot_id: int) -> str:
    """The hex colour of robot ``robot_id`` (ids count from 1), the same in every figure."""
    return ROBOT_PALETTE[(int(robot_id) - 1) % len(ROBOT_PALETTE)]


def hex_to_rgb(colour: str) -> tuple[int, int, int]:
    """``"#1f77b4"`` -> ``(31, 119, 180)``."""
    c = colour.lstrip("#")
    return int(c[0:2], 16), int(c[2:4], 16), int(c[4:6], 16)


def robot_rgb(robot_id: int) -> tuple[int, int, int]:
    """Robot colour as 0-255 RGB, for Pillow overlays and PyBullet visual shapes."""
    return hex_to_rgb(robot_colour(robot_id))


def mode_colours(names: Iterable[str]) -> dict[str, str]:
    """A colour per mode name: by position in ``names`` (automaton order), unique up to 8 modes.

    Beyond the palette's length the colour comes from a CRC of the name, so it is still the
    same for that name in every figure, though it may repeat another mode's colour.
    """
    out: dict[str, str] = {}
    for i, name in enumerate(dict.fromkeys(names)):
        if i < len(MODE_PALETTE):
            out[name] = MODE_PALETTE[i]
        else:
            out[name] = MODE_PALETTE[zlib.crc32(name.encode()) % len(MODE_PALETTE)]
    return out


def robot_label(robot_id: int) -> str:
    """The name a robot has in legends and axis labels."""
    return f"R{int(robot_id)}"
