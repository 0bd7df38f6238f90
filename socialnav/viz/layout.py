"""What the scene layer, the episode files and the viewer agree on: recording ids, entity paths, colours, blueprint.

Rerun pools every file that shares an application id and a recording id into one recording. All
files of one scene share the recording id :func:`scene_recording_id` (the scene's name): the scene
layer (``<scene>.rrd``, the replayed crowd, written once) and every episode of that scene, whatever
its method, seed or pedestrian. So ``rerun <scene>.rrd <episode>.rrd ...`` draws the episodes in
their crowd, and several methods' files for one pedestrian overlay on the same frames. Entity paths
keep them apart (:func:`agent_path`); the time line is the scene's ``frame`` (25 fps), shared by all.

Entity tree (metres, the scene's world frame):

- scene layer: ``world/bounds`` (static box); ``world/crowd/<id>`` one entity per replayed
  pedestrian: disc, label, 0.5 s velocity arrow, present from its first to its last frame.
- episode ``world/episodes/ped<P>/<method>/seed<k>`` (static): the agent's whole path, the replaced
  pedestrian's ground-truth path and the goal circle (the last two the same in every method's file);
  ``.../agent``: the agent's pose per frame and, in its own frame, the body outline (red while in
  contact), the heading arrow and the 16 risk sectors coloured by level; its events log (start,
  contacts, the end with the episode's metrics).
- ``plots/<panel>/ped<P>/<method>/seed<k>``: one time-series panel per unit (:data:`PANELS`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import rerun as rr
import rerun.blueprint as rrb
from rerun.blueprint.components import AbsoluteTimeRange

from socialnav.config import METHODS
from socialnav.methods import method_colour as registry_colour
from socialnav.methods import method_spec

if TYPE_CHECKING:
    from rerun.blueprint.api import VisualizerLike
    from rerun.encodings import EntityPathLike

APPLICATION_ID = "socialnav"
TIMELINE = "frame"

# Panels of the plots column: entity sub-tree -> (title, y range or None for automatic).
PANELS = {
    "distance": ("distance (m): to goal, nearest pedestrian", None),
    "speed": ("speed (m/s)", None),
    "turn": ("turn rate (deg/s)", None),
    "action": ("action index (0-34)", (0.0, 34.0)),
    "reward": ("learned reward", None),
}

# Colours (RGBA).
PEDESTRIAN_COLOUR = (90, 140, 220, 255)
REPLACED_COLOUR = (150, 150, 150, 90)      # the replaced pedestrian in the crowd, as `socialnav view` draws it
CONTACT_COLOUR = (235, 40, 40, 255)
GOAL_COLOUR = (60, 200, 90, 160)
GROUND_TRUTH_COLOUR = (170, 170, 170, 200)
BOUNDS_COLOUR = (120, 120, 120, 255)
RISK_COLOURS = {0: ("high", (235, 40, 40, 255)), 1: ("medium", (245, 150, 30, 255)), 2: ("low", (60, 190, 80, 110))}
# One colour per method, so overlaid agents and their plot lines tell apart: the registry's (MethodSpec.colour).
METHOD_COLOURS = {m: method_spec(m).colour for m in METHODS}


def scene_recording_id(scene: str) -> str:
    """The recording id of the scene layer and of every episode file of ``scene``."""
    return scene


def crowd_path(ped_id: int) -> str:
    return f"world/crowd/{int(ped_id)}"


def episode_path(ped_id: int) -> str:
    return f"world/episodes/ped{int(ped_id)}"


def agent_path(method: str, seed: int, ped_id: int) -> str:
    """``world/episodes/ped<P>/<method>/seed<k>``: the agent's path; its pose is ``<this>/agent``."""
    return f"{episode_path(ped_id)}/{method}/seed{int(seed)}"


def plot_path(panel: str, method: str, seed: int, ped_id: int) -> str:
    if panel not in PANELS:
        raise ValueError(f"unknown plot panel {panel!r}; expected one of {list(PANELS)}")
    return f"plots/{panel}/ped{int(ped_id)}/{method}/seed{int(seed)}"


def agent_label(method: str, seed: int) -> str:
    return f"{method} s{int(seed)}"


def method_colour(method: str) -> tuple[int, int, int, int]:
    """A method's colour (``socialnav.methods.MethodSpec.colour``); a scheduled baseline (``<controller>_k<N>``) has
    a darker shade of its controller's."""
    return registry_colour(method)


def _series_style(panel: str, method: str, seed: int) -> rr.SeriesLines:
    """Names and colours of one agent's series in ``panel`` (the files carry none, to stay small)."""
    who, colour = agent_label(method, seed), method_colour(method)
    if panel == "distance":
        dim = tuple(int(0.55 * v) for v in colour[:3]) + (255,)
        return rr.SeriesLines.from_fields(names=[f"{who}: to goal", f"{who}: nearest pedestrian"], colors=[colour, dim])
    return rr.SeriesLines.from_fields(names=[who], colors=[colour])


def blueprint(agents: list[tuple[str, int, int]] | None = None, frames: tuple[int, int] | None = None,
              bounds: tuple[float, float, float, float] | None = None,
              panels: list[str] | None = None) -> rrb.Blueprint:
    """The layout: the 2-D scene left; right, one time-series panel per unit (:data:`PANELS`) and the events.

    Args:
        agents: the ``(method, seed, ped_id)`` episodes shown. Their series get names and method colours,
            and the pedestrians they replace are drawn in the crowd as faint grey ghosts (where the
            human really walked), not as pedestrians the agent could meet.
        frames: the episodes' first and last frame, selected (and looped) in the time panel.
        bounds: ``(xmin, ymin, xmax, ymax)`` m that the scene view shows first (default: everything).
        panels: the plot panels to show (default: all of :data:`PANELS`).
    """
    agents = agents or []
    ghost: dict[EntityPathLike, list[VisualizerLike]] = {
        crowd_path(p): [rr.Points2D.from_fields(colors=[REPLACED_COLOUR], show_labels=False),
                        rr.Arrows2D.from_fields(colors=[REPLACED_COLOUR])] for p in sorted({a[2] for a in agents})}
    visual = None if bounds is None else rrb.VisualBounds2D(x_range=[bounds[0], bounds[2]],
                                                            y_range=[bounds[1], bounds[3]])
    scene_view = rrb.Spatial2DView(origin="world", name="scene", overrides=ghost, visual_bounds=visual)
    plots = []
    for panel in panels if panels is not None else list(PANELS):
        title, rng = PANELS[panel]
        styles: dict[EntityPathLike, VisualizerLike] = {plot_path(panel, m, k, p): _series_style(panel, m, k)
                                                        for m, k, p in agents}
        # The action index is held between decisions: step, not ramp, between the rows where it changes.
        defaults = [rr.SeriesLines.from_fields(interpolation_mode="StepAfter")] if panel == "action" else None
        plots.append(rrb.TimeSeriesView(origin=f"plots/{panel}", name=title, overrides=styles, defaults=defaults,
                                        axis_y=rrb.ScalarAxis(range=rng) if rng else None))
    right = rrb.Vertical(*plots, rrb.TextLogView(origin="world/episodes", name="events"))
    parts: list = [rrb.Horizontal(scene_view, right, column_shares=[3, 2])]
    if frames is not None:
        parts.append(rrb.TimePanel(timeline=TIMELINE, loop_mode="selection",
                                   time_selection=AbsoluteTimeRange(int(frames[0]), int(frames[1]))))
    return rrb.Blueprint(*parts, collapse_panels=True)
