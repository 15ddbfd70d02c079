"""The rerun view of a trace (``python -m replay view``): the maze, the knowledge map as it grows,
the low-level trajectory, subgoals and plans, monitor events, and the planner's numbers over time.

rerun's own viewer opens an ``.mcap`` with its built-in importer and shows our JSON channels as raw
blobs, so the InK view is built here from the trace: ``--save out.rrd`` writes a recording that
``rerun out.rrd`` opens anywhere, otherwise the viewer is spawned (or connected to). A blueprint
lays out the map, one plot per quantity, the event log and a legend. Timelines: ``step`` (env
samples) and ``goal``.

What the map shows: the map's extent outlined, cell coordinates along its bottom and left edges;
the knowledge map as it grows, drawn with the true maze: known free cells white, known walls red,
unknown cells dark slate where a wall is still unknown and light grey where free is. Every monitor
event that reports something is its own entity ``/map/events/NNNN_kind``, from its step on: a bump
at the wall it hit, a stall, a timeout or a failure (the ant on its back) where the body was when
it happened; events at one place are spread around it, not drawn over each other. Each goal's
trajectory is its own line (``/map/trajectory/goal_N``), bright while the goal runs and faded once
it ended, so that the current goal stands out of 75; the agent's state at every step is
``/map/agent``. The plots have only the quantities the trace holds (no belief-set panel for D*),
each over the whole run: samples per goal, samples per subgoal execution, belief-set size,
expected cost, planning seconds. The layout and the legend are named for the run.

rerun's 2D views grow y downward; the knowledge map's y grows upward, so every y is logged negated:
the picture reads the right way up (north is up). The map's images are mirrored back, so hovering
a cell shows its (x, y) as the log and the trace write it; hovered points (the agent's states)
show their y as -y.
"""

from __future__ import annotations

import sys

from pathlib import Path
from typing import Any

import numpy as np

from ink.lowlevel.monitor import Event
from ink.loop.outcome import Outcome
from ink.trace import EpisodeMsg, KnowledgeUpdate, Subgoal, WorldMsg
from ink.trace.picture import (EVENT_COLOURS, EVENT_LEVELS, EVENT_NAMES, FREE_C, GOAL_C, MAZE_FREE_C, MAZE_WALL_C,  # noqa: F401 - the view's palette
                               PLAN_C, START_C, STRAIGHT_C, UNKNOWN_FREE_C, UNKNOWN_WALL_C, WALL_C, grid_image,
                               knowledge_image, maze_image)
from ink.trace.visual import Place
from replay.rebuild import Recorded, load, trace_names

EXTENT_C = (200, 200, 210)
GOAL_COLOURS = [(60, 140, 255), (0, 190, 170), (250, 150, 40), (200, 90, 220), (150, 150, 255), (240, 90, 120),
                (100, 100, 240), (180, 160, 60)]
FADED_C = (150, 150, 165, 90)  # an ended goal's trajectory
COORD_C = (150, 150, 160)
MAX_LINE_POINTS = 2000  # a goal's trajectory line is thinned to this many points (every state is in /map/agent)
#: the plots: entity name, title; a plot is in the layout only where the trace has its values
PLOTS = (("goal_samples", "samples per goal"), ("subgoal_samples", "samples per subgoal execution"),
         ("belief_size", "belief-set size"), ("expected_cost", "expected cost to the goal"),
         ("planning_seconds", "planning seconds per decision"))
LEGEND = """**Map** (cells, y up): white free, red wall; unknown: dark = wall, light grey = free. **Events**: orange bump
(at the wall), cyan stall, violet timeout, magenta failed (where the body was). **Lines**: the current goal bright, ended goals grey;
black = the plan; green = start, gold = goal. One goal: the `goal` timeline, or `/map/trajectory/goal_N` in the blueprint."""


class Frame:
    """World geometry of a trace: knowledge cell -> world position, y negated for rerun."""

    def __init__(self, world: WorldMsg) -> None:
        self.place = Place.of(world)  # the trace's own geometry (its visual channels use it too)
        self.size, self.origin = self.place.size, self.place.origin
        self.h, self.w = len(world.walls), len(world.walls[0])

    def center(self, cells: Any) -> np.ndarray:
        return self.flip(self.place.centres(cells))

    def point(self, p: Any) -> np.ndarray:
        """Points in knowledge-cell units (a subgoal's ``target``; cell centres are ``(x + 0.5, y + 0.5)``)."""
        return self.flip(self.place.point(p))

    def aim(self, m: Any) -> np.ndarray:
        """Where a subgoal's execution drove: its ``target`` point (planner.subgoals=polyline), else its cell's centre."""
        return self.flip(self.place.aim(m))

    def positions(self, flat: list[float]) -> np.ndarray:
        return self.flip(self.place.states(flat))  # (the grid env's states are its cells)

    @staticmethod
    def flip(p: np.ndarray) -> np.ndarray:
        return p * np.array([1.0, -1.0])

    def image_transform(self) -> Any:
        """Places a grid image (a pixel a knowledge cell, row y = cell row y) over the maze, y up:
        mirrored in y, so that hovering a pixel of the map shows its cell's (x, y)."""
        import rerun as rr

        return rr.Transform3D(translation=[self.origin[0], -self.origin[1], 0.0], scale=[self.size, -self.size, 1.0])

    def extent(self) -> Any:
        """The outline of the map."""
        import rerun as rr

        top = -(self.origin[1] + self.h * self.size)
        return rr.Boxes2D(mins=[[self.origin[0], top]], sizes=[[self.w * self.size, self.h * self.size]],
                          colors=[EXTENT_C], radii=self.size * 0.03, draw_order=20.0)


def thinned(points: np.ndarray, most: int = MAX_LINE_POINTS) -> np.ndarray:
    """At most ``most`` of ``points``, evenly spaced, the first and the last kept."""
    if len(points) <= most:
        return points
    idx = np.unique(np.linspace(0, len(points) - 1, most).round().astype(int))
    return points[idx]


def spread(point: np.ndarray, k: int, size: float) -> np.ndarray:
    """Where the ``k``-th event at one place is drawn: the first at the place, the others on a
    sunflower spiral around it (golden angle), so that none hides another."""
    if k == 0:
        return point
    angle = k * 2.399963
    return point + 0.16 * size * np.sqrt(k) * np.array([np.cos(angle), np.sin(angle)])


def event_place(kind: str, cell: Any, last: np.ndarray | None, frame: Frame) -> np.ndarray:
    """Where an event happened: a bump at the wall it hit (its cell); a stall, a timeout or a
    failure where the body was when the execution ended (its cell is the subgoal's); a fall or a
    righting where the body was then (``last``: the state at the event's ``at``)."""
    if kind == Event.BUMP or last is None:
        return frame.center([cell])[0]
    return last


def event_state(at: int, n: int) -> int:
    """The execution state an event belongs to: its own ``at`` (a fall, a righting), else the last."""
    return at if 0 <= at < n else n - 1


def coordinate_labels(frame: Frame) -> tuple[np.ndarray, list[str]]:
    """Cell coordinates along the map's bottom and left edges (about ten per edge)."""
    step_x, step_y = max(1, round(frame.w / 10)), max(1, round(frame.h / 10))
    xs = [(x, -1) for x in range(0, frame.w, step_x)]
    ys = [(-1, y) for y in range(0, frame.h, step_y)]
    return frame.center(xs + ys), [str(x) for x, _ in xs] + [str(y) for _, y in ys]


def plots_of(rec: Recorded) -> list[str]:
    """The plots this trace has values for (:data:`PLOTS`' names)."""
    subgoals = [r.message for r in rec.trace.records if isinstance(r.message, Subgoal)]
    has = {"goal_samples": any(isinstance(r.message, EpisodeMsg) and r.message.outcome != Outcome.RUNNING
                               for r in rec.trace.records),
           "subgoal_samples": any(len(m.positions) > 2 for m in subgoals),  # the grid's executions are all one step
           "belief_size": any(m.belief_size is not None for m in subgoals),
           "expected_cost": any(m.expected_cost is not None for m in subgoals),
           "planning_seconds": bool(subgoals)}
    return [name for name, _ in PLOTS if has[name]]


def plot_tops(rec: Recorded) -> dict[str, float]:
    """The largest value of each plot the trace has (its y axis runs from 0 to a little above it:
    a lone value, one goal's samples, is then a dot inside the plot, not one on its edge)."""
    subgoals = [r.message for r in rec.trace.records if isinstance(r.message, Subgoal)]
    values = {"goal_samples": [m.samples for m in rec.trace.on("/episode") if m.outcome != Outcome.RUNNING],
              "subgoal_samples": [len(m.positions) // 2 for m in subgoals if m.positions],
              "belief_size": [m.belief_size for m in subgoals if m.belief_size is not None],
              "expected_cost": [m.expected_cost for m in subgoals if m.expected_cost is not None],
              "planning_seconds": [m.seconds for m in subgoals]}
    return {k: float(max(v)) for k, v in values.items() if v and np.isfinite(max(v)) and max(v) > 0}


def unfinished(rec: Recorded) -> str:
    """Why the run the trace holds did not end as a run ends: "CUT" (the file ends mid-run: a kill,
    a crash, a copy cut short) or "INTERRUPTED" (Ctrl-C or SIGTERM), else ""."""
    if rec.trace.truncated:
        return "CUT"
    episodes = rec.trace.on("/episode")
    return "INTERRUPTED" if episodes and episodes[-1].outcome == "interrupted" else ""


def run_title(rec: Recorded) -> str:
    """What names a run: planner, env, layout, seed and the trace's file name; and a run that did
    not end says so first."""
    from omegaconf import OmegaConf

    planner = OmegaConf.select(rec.config, "planner.name", default="?")
    seed = OmegaConf.select(rec.config, "seed", default="?")
    state = unfinished(rec)
    return (f"[{state}] " if state else "") + f"{planner} on {rec.world.env} {rec.world.layout_name}, seed {seed} ({Path(rec.path).name})"


def blueprint(last_step: int = 0, play_seconds: float = 5.0, prefix: str = "", title: str = "InK run",
              plots: list[str] | None = None, tops: dict[str, float] | None = None, belief: bool = False) -> Any:
    """The layout, named ``title``: the map and legend, and one plot per name of ``plots`` (default:
    all), each over the whole run; the ``step`` timeline plays the run in about ``play_seconds``,
    then stops; every origin under ``prefix`` (rerun's --entity-path-prefix)."""
    import rerun.blueprint as rrb

    whole = rrb.TimeAxis(view_range=rrb.TimeRange(start=rrb.TimeRangeBoundary.absolute(seq=0),
                                                  end=rrb.TimeRangeBoundary.absolute(seq=last_step + max(1, last_step // 40))))
    names = dict(PLOTS)
    tops = tops or {}

    def y_axis(name: str) -> Any:
        return rrb.ScalarAxis(range=(0.0, 1.15 * tops[name])) if name in tops else None

    views = [rrb.TimeSeriesView(origin=f"{prefix}/plots/{name}", name=names[name], axis_x=whole, axis_y=y_axis(name))
             for name in (plots if plots is not None else list(names))]
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(rrb.Spatial2DView(origin=f"{prefix}/map", name="maze and knowledge map (cells, y up)"),
                         *([rrb.Spatial2DView(origin=f"{prefix}/belief", name="what BWTS believed: per cell, the share of "
                                              "its worlds (by weight) with a wall there: white none, dark red all")]
                           if belief else []),
                         rrb.TextDocumentView(origin=f"{prefix}/legend", name="legend"), row_shares=[5, *([3] if belief else []), 1]),
            rrb.Vertical(*views, rrb.TextLogView(origin=f"{prefix}/log", name="events"),
                         row_shares=[2] * len(views) + [3]),
            column_shares=[3, 2], name=title),
        # (rerun 0.45 moved the play state out of the blueprint: the viewer opens the step timeline as it likes)
        rrb.TimePanel(timeline="step", state="collapsed", fps=max(30.0, last_step / play_seconds),
                     loop_mode="Off"),
        collapse_panels=True)


def log_static(rec: Recorded, rr_rec: Any, frame: Frame, prefix: str = "") -> None:
    """The maze, the map's extent, its coordinates, the start, the plots' styles and the legend."""
    import rerun as rr

    rr_rec.log(f"{prefix}/map/grid", frame.image_transform(), static=True)
    rr_rec.log(f"{prefix}/map/grid/maze", rr.Image(maze_image(rec.true_walls), draw_order=-10.0), static=True)
    rr_rec.log(f"{prefix}/map/extent", frame.extent(), static=True)
    where, labels = coordinate_labels(frame)
    rr_rec.log(f"{prefix}/map/coordinates", rr.Points2D(where, radii=frame.size * 0.02, colors=[COORD_C], labels=labels,
                                                        show_labels=True), static=True)
    rr_rec.log(f"{prefix}/map/start", rr.Points2D(frame.center([rec.world.start]), radii=frame.size * 0.2,
                                                   colors=[START_C], labels=["start"]), static=True)
    for name in ("goal_samples", "subgoal_samples"):  # a point per goal / execution, not a line through time
        rr_rec.log(f"{prefix}/plots/{name}", rr.SeriesPoints(markers="circle", marker_sizes=3.0), static=True)
    rr_rec.log(f"{prefix}/legend", rr.TextDocument(f"**{run_title(rec)}**\n\n{LEGEND}", media_type=rr.MediaType.MARKDOWN),
               static=True)


def log_trace(rec: Recorded, rr_rec: Any, prefix: str = "") -> None:
    """Log one recorded run into a rerun recording: one pass over the messages in emission order,
    logging each entity as its message comes (one function, so the order of the stream is the
    order of the recording; one branch per message type)."""
    import rerun as rr

    frame = Frame(rec.world)
    shape = (frame.h, frame.w)
    log_static(rec, rr_rec, frame, prefix)
    state = np.zeros(shape, dtype=np.int8)  # 0 unknown, 1 free, 2 wall
    events = 0
    at_place: dict[tuple[int, int], int] = {}  # events drawn at each knowledge cell so far
    steps, xy, heading_steps, headings, heading_xy = [], [], [], [], []
    goal_xy: list[np.ndarray] = []  # this goal's states so far
    dirty = True
    goal_index = 0

    def trajectory(goal: int, faded: bool) -> None:
        if not goal_xy:
            return
        colour = GOAL_COLOURS[goal % len(GOAL_COLOURS)]
        rr_rec.log(f"{prefix}/map/trajectory/goal_{goal}",
                   rr.LineStrips2D([thinned(np.concatenate(goal_xy))], radii=frame.size * (0.02 if faded else 0.035),
                                   colors=[FADED_C if faded else colour], draw_order=5.0 if faded else 10.0))
        # (no label: the goal's marker says "goal N"; its line is /map/trajectory/goal_N)

    beliefs = belief_shares(rec)
    if beliefs:
        rr_rec.log(f"{prefix}/belief", frame.image_transform(), static=True)
    for r in rec.trace.records:
        m = r.message
        rr_rec.set_time("step", sequence=m.step)
        rr_rec.set_time("goal", sequence=goal_index)
        if beliefs and id(m) in beliefs:  # what BWTS believed as it decided
            rr_rec.log(f"{prefix}/belief/share", rr.Image(belief_image(beliefs[id(m)][0])))
        if isinstance(m, KnowledgeUpdate):
            state[m.cell[1], m.cell[0]] = 2 if m.value == "wall" else 1
            dirty = True
            continue
        if dirty:  # the map as it is now, before the next decision or episode record
            rr_rec.log(f"{prefix}/map/grid/knowledge", rr.Image(knowledge_image(state, rec.true_walls), draw_order=-5.0))
            dirty = False
        if isinstance(m, EpisodeMsg):
            goal_index = m.goal_index
            rr_rec.set_time("goal", sequence=goal_index)
            if m.outcome == Outcome.RUNNING:
                goal_xy = []
                rr_rec.log(f"{prefix}/log", rr.TextLog(f"step {m.step}: goal {m.goal_index} {tuple(m.start)} -> {tuple(m.goal)}",
                                                       level="INFO"))
                rr_rec.log(f"{prefix}/map/goal", rr.Points2D(frame.center([m.goal]), radii=frame.size * 0.3,
                                                              colors=[GOAL_C], labels=[f"goal {m.goal_index}"]))
            else:
                level = "INFO" if m.outcome == Outcome.REACHED else "WARN"
                rr_rec.log(f"{prefix}/log", rr.TextLog(f"step {m.step}: goal {m.goal_index} {m.outcome}: {m.steps} steps, "
                                                       f"{m.samples} samples" + (f" ({m.message})" if m.message else ""),
                                                       level=level))
                rr_rec.log(f"{prefix}/plots/goal_samples", rr.Scalars(float(m.samples)))
                trajectory(m.goal_index, faded=True)
        elif isinstance(m, Subgoal):
            rr_rec.log(f"{prefix}/map/subgoal", rr.Points2D(frame.aim(m), radii=frame.size * 0.15,
                                                             colors=[(255, 255, 255)]))
            if m.path is not None:
                rr_rec.log(f"{prefix}/map/plan", rr.LineStrips2D([frame.center(m.path)], colors=[PLAN_C],
                                                                  radii=frame.size * 0.04))
            if m.crossed:  # a straight move past the next cell (planner.subgoals=line_of_sight)
                rr_rec.log(f"{prefix}/map/straight", rr.LineStrips2D([np.concatenate([frame.center([m.from_cell]), frame.aim(m)])],
                                                                      radii=frame.size * 0.05,
                                                                      colors=[STRAIGHT_C]))
            for name, value in (("belief_size", m.belief_size), ("expected_cost", m.expected_cost),
                                ("planning_seconds", m.seconds)):
                if value is not None:
                    rr_rec.log(f"{prefix}/plots/{name}", rr.Scalars(float(value)))
            pos = frame.positions(m.positions)
            n = len(pos)
            steps += range(m.step + 1, m.step + 1 + n)
            xy.append(pos)
            if m.orientation is not None and n:
                q = np.asarray(m.orientation, dtype=float).reshape(-1, 4)
                yaw = np.arctan2(2 * (q[:, 0] * q[:, 3] + q[:, 1] * q[:, 2]), 1 - 2 * (q[:, 2] ** 2 + q[:, 3] ** 2))
                heading_steps += range(m.step + 1, m.step + 1 + n)
                headings.append(np.stack([np.cos(yaw), -np.sin(yaw)], 1) * frame.size * 0.3)
                heading_xy.append(pos)
            rr_rec.set_time("step", sequence=m.step + n)
            if n:
                rr_rec.log(f"{prefix}/plots/subgoal_samples", rr.Scalars(float(n)))
                goal_xy.append(pos)
                trajectory(m.goal_index, faded=False)
            for e in m.events:
                if e.kind == Event.REACHED:
                    continue
                i = event_state(e.at, n)
                place = event_place(e.kind, e.cell, pos[i] if n else None, frame)
                if i != n - 1:  # a fall or a righting: shown from the step it happened
                    rr_rec.set_time("step", sequence=m.step + 1 + i)
                key = tuple(np.floor((frame.flip(place) - frame.origin) / frame.size).astype(int))
                k = at_place.get(key, 0)
                at_place[key] = k + 1
                rr_rec.log(f"{prefix}/map/events/{events:04d}_{e.kind}",
                           rr.Points2D([spread(place, k, frame.size)], radii=frame.size * 0.14, colors=[EVENT_COLOURS[e.kind]],
                                       labels=[EVENT_NAMES[e.kind]], show_labels=e.kind != Event.BUMP, draw_order=30.0))
                events += 1
                rr_rec.log(f"{prefix}/log", rr.TextLog(f"step {m.step + 1 + i}: {e.kind} at {tuple(e.cell)} (subgoal {tuple(m.cell)})",
                                                       level=EVENT_LEVELS.get(e.kind, "INFO")))
                rr_rec.set_time("step", sequence=m.step + n)
    if steps:
        all_xy = np.concatenate(xy)
        rr_rec.send_columns(f"{prefix}/map/agent", indexes=[rr.TimeColumn("step", sequence=steps)],
                            columns=rr.Points2D.columns(positions=all_xy, radii=[frame.size * 0.1] * len(all_xy),
                                                        colors=[(90, 170, 255)] * len(all_xy)))
    if heading_steps:
        rr_rec.send_columns(f"{prefix}/map/heading", indexes=[rr.TimeColumn("step", sequence=heading_steps)],
                            columns=rr.Arrows2D.columns(origins=np.concatenate(heading_xy), vectors=np.concatenate(headings)))
    state = unfinished(rec)
    if state:  # where the run stopped, and why, at its last step
        last = max((r.message.step for r in rec.trace.records), default=0)
        rr_rec.set_time("step", sequence=last)
        why = rec.trace.error if state == "CUT" else "stopped by Ctrl-C or SIGTERM"
        rr_rec.log(f"{prefix}/log", rr.TextLog(f"step {last}: {state.lower()}: the run ends here ({why})", level="ERROR"))
        if steps:
            rr_rec.log(f"{prefix}/map/stopped", rr.Points2D([np.concatenate(xy)[-1]], radii=frame.size * 0.3,
                                                              colors=[(255, 0, 0)], labels=[state.lower()], draw_order=40.0))


def stream(name: str, recording_id: str | None = None) -> Any:
    """A rerun recording stream whose chunks are cut by size only, never by time: the same trace
    gives the same chunks wherever it is sent (a file, stdout, a viewer), so ``rerun rrd compare``
    can tell two views apart by their data alone. The view is logged in one go, then flushed."""
    import datetime

    import rerun as rr

    return rr.RecordingStream(name, recording_id=recording_id, batcher_config=rr.ChunkBatcherConfig(
        flush_tick=datetime.timedelta(days=1), flush_num_bytes=2 * 1024 * 1024))


def recording(save: str | None, connect: bool = False, name: str = "ink", layout: Any = None,
              title: str | None = None) -> Any:
    rec = stream(name)
    if title:
        rec.send_recording_name(title)  # what the viewer's recording list and selector show
    layout = layout if layout is not None else blueprint()
    if save:  # in memory, written by finish(): rerun's own file sink hangs on a full disk (rerun 0.46)
        rec.memory = rec.memory_recording()
        rec.send_blueprint(layout, make_active=True, make_default=True)
    elif connect:
        rec.connect_grpc(default_blueprint=layout)
    else:
        rec.spawn(default_blueprint=layout)
    return rec


def run_blueprint(rec: Recorded, play_seconds: float = 5.0, prefix: str = "") -> tuple[str, Any]:
    """The run's title and its layout: the plots it has values for, over its whole step range."""
    last = max((r.message.step for r in rec.trace.records), default=0)
    title = run_title(rec)
    return title, blueprint(last, play_seconds, prefix=prefix, title=title, plots=plots_of(rec), tops=plot_tops(rec),
                            belief=believes_a_prior(rec))


#: a cell walled in every world of the belief set; white: in none (a share in between, in between)
BELIEF_WALL_C, BELIEF_FREE_C = np.array([120, 0, 20]), np.array([255, 255, 255])


def believes_a_prior(rec: Recorded) -> bool:
    """The run is BWTS over a fixed prior (``planner=bwts`` with ``planner.belief``): its belief sets can be drawn."""
    return rec.planner_name == "bwts" and rec.config.planner.get("belief") is not None


def belief_shares(rec: Recorded) -> dict[int, tuple[np.ndarray, int]] | None:
    """What BWTS believed at each decision of a run of BWTS over a fixed prior (``planner=bwts``
    with ``planner.belief``), by ``id`` of the decision's message: per cell ``[y, x]``, the share of
    the belief set's worlds, by weight, that have a wall there, and how many worlds it held. The set
    is the prior's worlds (:func:`ink.build.prior_belief`, as the run built it for each goal)
    consistent with the knowledge map the decision saw. None for any other run (InK-BWTS generates
    its sets inside the planner, from a box that the trace does not record)."""
    if not believes_a_prior(rec):
        return None
    pc = rec.config.planner
    from ink.build import prior_belief

    priors: dict[tuple, Any] = {}
    out: dict[int, tuple[np.ndarray, int]] = {}
    for ep, m, knowledge in rec.maps_at_decisions():
        key = (tuple(ep.start), tuple(ep.goal))
        if key not in priors:
            priors[key] = prior_belief(str(pc.belief), str(rec.config.env.name), rec.shape, key[0], key[1],
                                       pc.get("weights"))
        belief = priors[key]
        idx = np.flatnonzero(belief.consistent_with(knowledge))
        if not len(idx):
            continue
        out[id(m)] = (belief.mean(np.moveaxis(belief.walls[idx], 0, -1).astype(float), idx), len(idx))
    return out


def belief_image(share: np.ndarray) -> np.ndarray:
    """The shares ``[y, x]`` (0 to 1) as an RGB image, white (no world walls the cell) to dark red (every world does)."""
    return (BELIEF_FREE_C + share[..., None] * (BELIEF_WALL_C - BELIEF_FREE_C)).round().astype(np.uint8)


def view(path: str, save: str | None = None, connect: bool = False, play_seconds: float = 5.0) -> None:
    rec = load(path)
    for line in rec.warnings():
        print(line, file=sys.stderr)
    title, layout = run_blueprint(rec, play_seconds)
    with saved(save) as tmp:
        rr_rec = recording(tmp and str(tmp), connect, "ink_replay", layout, title)
        log_trace(rec, rr_rec)
        finish(rr_rec, tmp)
    if save:
        print(f"wrote {save} (open it with: rerun {save})")


def saved(save: str | None) -> Any:
    """Where a ``--save`` recording is written while it is made (:func:`ink.output.atomic`: the .rrd
    is renamed into place whole), or a context giving None when the view goes to a viewer."""
    import contextlib

    from ink.output import atomic

    return atomic(save) if save else contextlib.nullcontext()


def finish(rr_rec: Any, save: Any) -> None:
    """Everything logged is sent; a saved recording (held in memory) is written to ``save``."""
    rr_rec.flush()
    if save:
        Path(save).write_bytes(rr_rec.memory.drain_as_bytes())


CANDIDATE_COLOURS = [(60, 140, 255), (250, 150, 40), (0, 190, 170), (200, 90, 220), (240, 220, 70)]
CANDIDATE_NAMES = ["blue", "orange", "teal", "purple", "yellow"]


RECORDED_C = (150, 150, 150, 160)  # the recorded path: wide, under the candidates (a candidate on it leaves it seen)


def compare_title(rec: Recorded, stem: str) -> str:
    """A compare panel's title: the recorded planner and env (and the file, to tell runs apart)."""
    return f"recorded {rec.planner_name} on {rec.world.env} {rec.world.layout_name} ({stem}): candidates' closed-loop paths"


def compare_numbers(records: list[Recorded], paths: dict, stems: list[str], planners: list[str]) -> str:
    """The numbers the paths show, a markdown table: per trace and goal, the recorded run's
    decisions and bumps, then each candidate's (steps: moves in the abstraction, a bump included)."""
    head = "| trace | goal | recorded | " + " | ".join(planners) + " |\n|" + " --- |" * (3 + len(planners))
    rows = []
    for rec, stem in zip(records, stems):
        got = paths.get(rec.path, {})
        for ep in rec.finished:
            bumps = sum(1 for d in ep.decisions for e in d.events if e.kind == Event.BUMP)
            cells = [f"{len(got[(p, ep.goal_index)][0]) - 1} steps, {len(got[(p, ep.goal_index)][1])} bumps"
                     if (p, ep.goal_index) in got else "-" for p in planners]
            rows.append(f"| {stem} | {ep.goal_index} | {len(ep.decisions)} steps, {bumps} bumps | " + " | ".join(cells) + " |")
    return head + "\n" + "\n".join(rows)


def compare_blueprint(stems: list[str], titles: list[str] | None = None) -> Any:
    import rerun.blueprint as rrb

    views = [rrb.Spatial2DView(origin=f"/map/{s}", name=t) for s, t in zip(stems, titles or stems)]
    return rrb.Blueprint(rrb.Vertical(rrb.Grid(*views), rrb.TextDocumentView(origin="/legend", name="legend"),
                                      row_shares=[6, 2]), collapse_panels=True)


def compare_view(records: list[Recorded], paths: dict, save: str | None = None) -> None:
    """Each trace's maze with its start and goal, the recorded path (grey) and each candidate's
    closed-loop path with its bumps (dots in its colour), side by side; ``paths[trace][(planner, goal)]`` is
    ``(cells, bump cells)`` from :func:`replay.compare.closed_loop`."""
    stems = trace_names([r.path for r in records])
    titles = [compare_title(r, s) for r, s in zip(records, stems)]
    with saved(save) as tmp:
        rr_rec = recording(tmp and str(tmp), name="ink_replay_compare", layout=compare_blueprint(stems, titles))
        _log_compare(rr_rec, records, paths, stems)
        finish(rr_rec, tmp)
    if save:
        print(f"wrote {save} (open it with: rerun {save})")


def _log_compare(rr_rec: Any, records: list[Recorded], paths: dict, stems: list[str]) -> None:
    import rerun as rr

    planners = sorted({p for rec in records for (p, _g) in paths.get(rec.path, {})})
    legend = ["**Paths in the symbolic abstraction** (knowledge cells, each decision's cell; not the low level's "
              "trajectory): wide grey = the recorded run, under the candidates, side by side beside it: "
              + ", ".join(f"{p} = {CANDIDATE_NAMES[i % len(CANDIDATE_NAMES)]}" for i, p in enumerate(planners))
              + ". Dots on walls, in the candidate's colour = its bumps; green dot = start, gold = goal; black = the true walls.",
              compare_numbers(records, paths, stems, planners)]
    rr_rec.log("/legend", rr.TextDocument("\n\n".join(legend), media_type=rr.MediaType.MARKDOWN), static=True)
    for rec, stem in zip(records, stems):
        frame = Frame(rec.world)
        base = f"/map/{stem}"
        rr_rec.log(f"{base}/grid", frame.image_transform(), static=True)
        rr_rec.log(f"{base}/grid/maze", rr.Image(grid_image([(rec.true_walls, MAZE_WALL_C), (~rec.true_walls, FREE_C)],
                                                            (frame.h, frame.w)), draw_order=-10.0), static=True)
        rr_rec.log(f"{base}/extent", frame.extent(), static=True)
        for ep in rec.finished:
            rr_rec.log(f"{base}/goal_{ep.goal_index}/start_goal",
                       rr.Points2D(frame.center([ep.start, ep.goal]), radii=frame.size * 0.2, colors=[START_C, GOAL_C],
                                   labels=[f"start {ep.goal_index}", f"goal {ep.goal_index}"]), static=True)
            recorded = [ep.start] + [tuple(d.end_cell) for d in ep.decisions]
            rr_rec.log(f"{base}/goal_{ep.goal_index}/recorded", rr.LineStrips2D([frame.center(recorded)], radii=frame.size * 0.16,
                                                                               colors=[RECORDED_C], draw_order=1.0), static=True)
        for (planner, goal), (cells, bumped) in sorted(paths.get(rec.path, {}).items()):
            i = planners.index(planner)
            colour = CANDIDATE_COLOURS[i % len(CANDIDATE_COLOURS)]
            jitter = (i - (len(planners) - 1) / 2) * frame.size * 0.08  # side by side, not on top of each other
            rr_rec.log(f"{base}/goal_{goal}/{planner}/path", rr.LineStrips2D([frame.center(cells) + jitter], radii=frame.size * 0.04,
                                                                             colors=[colour], draw_order=2.0), static=True)
            if bumped:
                rr_rec.log(f"{base}/goal_{goal}/{planner}/bumps",
                           rr.Points2D(frame.center(bumped) + jitter, radii=frame.size * 0.15, colors=[colour]), static=True)
