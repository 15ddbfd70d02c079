"""The rerun view of a trace (``python -m replay view``): the maze, the knowledge map as it grows,
the low-level trajectory, subgoals and plans, monitor events, and the planner's numbers over time.

rerun's own viewer opens an ``.mcap`` with its built-in importer and shows our JSON channels as raw
blobs, so the InK view is built here from the trace: ``--save out.rrd`` writes a recording that
``rerun out.rrd`` opens anywhere, otherwise the viewer is spawned (or connected to). A blueprint
lays out the map, the plots and the log. Timelines: ``step`` (env samples) and ``goal``.

rerun's 2D views grow y downward; the knowledge map's y grows upward, so every y is logged negated:
the picture reads the right way up (north is up) and hovered y values are shown as -y.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ink.lowlevel.monitor import Event
from ink.loop.outcome import Outcome
from ink.trace import EpisodeMsg, KnowledgeUpdate, Subgoal, WorldMsg
from replay.rebuild import Recorded, load

UNKNOWN, FREE_C, WALL_C = (0, 0, 0, 0), (90, 170, 110, 150), (210, 60, 60, 220)  # knowledge map (RGBA)
MAZE_C = (140, 140, 150, 110)  # the true walls, dimmed
EVENT_COLOURS = {Event.BUMP: (255, 80, 40), Event.REACHED: (80, 220, 120), Event.STALLED: (240, 200, 40),
                 Event.TIMEOUT: (240, 140, 40), Event.FAILED: (255, 0, 255)}


class Frame:
    """World geometry of a trace: knowledge cell -> world position, y negated for rerun."""

    def __init__(self, world: WorldMsg) -> None:
        self.size = world.scale / world.resolution
        self.origin = np.array(world.origin, dtype=float)
        self.h, self.w = len(world.walls), len(world.walls[0])
        self.grid = world.env == "grid"

    def center(self, cells: Any) -> np.ndarray:
        c = np.asarray(cells, dtype=float).reshape(-1, 2)
        return self.flip(self.origin + (c + 0.5) * self.size)

    def positions(self, flat: list[float]) -> np.ndarray:
        p = np.asarray(flat, dtype=float).reshape(-1, 2)
        return self.flip(p + 0.5 if self.grid else p)  # the grid env's states are its cells

    @staticmethod
    def flip(p: np.ndarray) -> np.ndarray:
        return p * np.array([1.0, -1.0])

    def image_transform(self) -> Any:
        """Places a grid image (a pixel a knowledge cell, top row first) over the maze, y up."""
        import rerun as rr

        top = -(self.origin[1] + self.h * self.size)
        return rr.Transform3D(translation=[self.origin[0], top, 0.0], scale=[self.size, self.size, 1.0])


def grid_image(mask_by_colour: list[tuple[np.ndarray, tuple]], shape: tuple[int, int]) -> np.ndarray:
    """An RGBA image of a grid ``[y, x]`` (y up), top row first: each mask painted in its colour."""
    img = np.zeros((*shape, 4), dtype=np.uint8)
    for mask, colour in mask_by_colour:
        img[mask] = colour
    return img[::-1]


def blueprint() -> Any:
    import rerun.blueprint as rrb

    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial2DView(origin="/map", name="maze and knowledge map (y up)"),
            rrb.Vertical(rrb.TimeSeriesView(origin="/plots/samples", name="cumulative samples"),
                         rrb.TimeSeriesView(origin="/plots/planner", name="belief-set size, expected cost"),
                         rrb.TextLogView(origin="/log", name="events"), row_shares=[2, 2, 3]),
            column_shares=[1, 1]),
        # (rerun 0.45 moved the play state out of the blueprint: the viewer opens the step timeline as it likes)
        rrb.TimePanel(timeline="step", state="collapsed"),
        collapse_panels=True)


def log_trace(rec: Recorded, rr_rec: Any, prefix: str = "") -> None:
    """Log one recorded run into a rerun recording: one pass over the messages in emission order,
    logging each entity as its message comes (one function, so the order of the stream is the
    order of the recording)."""
    import rerun as rr

    world, frame = rec.world, Frame(rec.world)
    shape = (frame.h, frame.w)
    rr_rec.log(f"{prefix}/map/grid", frame.image_transform(), static=True)
    rr_rec.log(f"{prefix}/map/grid/maze", rr.Image(grid_image([(rec.true_walls, MAZE_C)], shape), draw_order=-10.0),
               static=True)
    rr_rec.log(f"{prefix}/map/start_goal", rr.Points2D(frame.center([world.start, world.goal]), radii=frame.size * 0.18,
                                                        colors=[(80, 160, 255), (255, 215, 0)], labels=["start", "goal"]),
               static=True)
    state = np.zeros(shape, dtype=np.int8)  # 0 unknown, 1 free, 2 wall
    samples = 0
    steps, xy, heading_steps, headings, heading_xy = [], [], [], [], []
    dirty = True
    goal_index = 0
    for r in rec.trace.records:
        m = r.message
        rr_rec.set_time("step", sequence=m.step)
        rr_rec.set_time("goal", sequence=goal_index)
        if isinstance(m, KnowledgeUpdate):
            state[m.cell[1], m.cell[0]] = 2 if m.value == "wall" else 1
            dirty = True
            continue
        if dirty:  # the map as it is now, before the next decision or episode record
            img = grid_image([(state == 1, FREE_C), (state == 2, WALL_C)], shape)
            rr_rec.log(f"{prefix}/map/grid/knowledge", rr.Image(img, draw_order=-5.0))
            dirty = False
        if isinstance(m, EpisodeMsg):
            goal_index = m.goal_index
            if m.outcome == Outcome.RUNNING:
                rr_rec.log(f"{prefix}/log", rr.TextLog(f"goal {m.goal_index}: {tuple(m.start)} -> {tuple(m.goal)}", level="INFO"))
                rr_rec.log(f"{prefix}/map/goal", rr.Points2D(frame.center([m.goal]), radii=frame.size * 0.25,
                                                              colors=[(255, 215, 0)], labels=[f"goal {m.goal_index}"]))
            else:
                level = "INFO" if m.outcome == Outcome.REACHED else "WARN"
                rr_rec.log(f"{prefix}/log", rr.TextLog(f"goal {m.goal_index} {m.outcome}: {m.steps} steps, {m.samples} samples"
                                                       + (f" ({m.message})" if m.message else ""), level=level))
        elif isinstance(m, Subgoal):
            rr_rec.log(f"{prefix}/map/subgoal", rr.Points2D(frame.center([m.cell]), radii=frame.size * 0.15,
                                                             colors=[(255, 255, 255)]))
            if m.path is not None:
                rr_rec.log(f"{prefix}/map/plan", rr.LineStrips2D([frame.center(m.path)], colors=[(255, 255, 255, 160)],
                                                                  radii=frame.size * 0.04))
            if m.belief_size is not None:
                rr_rec.log(f"{prefix}/plots/planner/belief_size", rr.Scalars(float(m.belief_size)))
            if m.expected_cost is not None:
                rr_rec.log(f"{prefix}/plots/planner/expected_cost", rr.Scalars(float(m.expected_cost)))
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
            samples += n
            rr_rec.set_time("step", sequence=m.step + n)
            rr_rec.log(f"{prefix}/plots/samples", rr.Scalars(float(samples)))
            if n:
                rr_rec.log(f"{prefix}/map/trajectory", rr.LineStrips2D([np.concatenate(xy[-200:])], radii=frame.size * 0.03,
                                                                        colors=[(90, 170, 255)]))
            for e in m.events:
                colour = EVENT_COLOURS.get(e.kind, (255, 255, 255))
                if e.kind != Event.REACHED:
                    rr_rec.log(f"{prefix}/map/events", rr.Points2D(frame.center([e.cell]), radii=frame.size * 0.2,
                                                                    colors=[colour], labels=[e.kind]))
                    rr_rec.log(f"{prefix}/log", rr.TextLog(f"{e.kind} at {tuple(e.cell)} (subgoal {tuple(m.cell)})",
                                                           level="WARN" if e.kind == Event.FAILED else "DEBUG"))
    if steps:
        all_xy = np.concatenate(xy)
        rr_rec.send_columns(f"{prefix}/map/agent", indexes=[rr.TimeColumn("step", sequence=steps)],
                            columns=rr.Points2D.columns(positions=all_xy, radii=[frame.size * 0.1] * len(all_xy),
                                                        colors=[(90, 170, 255)] * len(all_xy)))
    if heading_steps:
        rr_rec.send_columns(f"{prefix}/map/heading", indexes=[rr.TimeColumn("step", sequence=heading_steps)],
                            columns=rr.Arrows2D.columns(origins=np.concatenate(heading_xy), vectors=np.concatenate(headings)))


def recording(save: str | None, connect: bool = False, name: str = "ink") -> Any:
    import rerun as rr

    rec = rr.RecordingStream(name)
    if save:
        rec.save(save, default_blueprint=blueprint())
    elif connect:
        rec.connect_grpc(default_blueprint=blueprint())
    else:
        rec.spawn(default_blueprint=blueprint())
    return rec


def view(path: str, save: str | None = None, connect: bool = False) -> None:
    rec = load(path)
    if rec.trace.warning:
        import sys

        print(rec.trace.warning, file=sys.stderr)
    rr_rec = recording(save, connect, "ink_replay")
    log_trace(rec, rr_rec)
    rr_rec.flush() if hasattr(rr_rec, "flush") else None
    if save:
        print(f"wrote {save} (open it with: rerun {save})")


def compare_view(records: list[Recorded], paths: dict, save: str | None = None) -> None:
    """The candidates' closed-loop paths side by side, over each trace's maze."""
    import rerun as rr

    rr_rec = recording(save, name="ink_replay_compare")
    colours = [(90, 170, 255), (255, 140, 40), (120, 220, 120), (230, 90, 200), (255, 230, 80)]
    for rec in records:
        frame = Frame(rec.world)
        base = f"/map/{Path(rec.path).stem}"
        rr_rec.log(f"{base}/grid", frame.image_transform(), static=True)
        rr_rec.log(f"{base}/grid/maze", rr.Image(grid_image([(rec.true_walls, MAZE_C)], (frame.h, frame.w))), static=True)
        for i, ((planner, goal), cells) in enumerate(sorted(paths.get(rec.path, {}).items())):
            jitter = (i - 2) * frame.size * 0.06  # side by side, not on top of each other
            rr_rec.log(f"{base}/{planner}/goal_{goal}", rr.LineStrips2D([frame.center(cells) + jitter], radii=frame.size * 0.05,
                                                                        colors=[colours[i % len(colours)]], labels=[planner]),
                       static=True)
    if save:
        print(f"wrote {save} (open it with: rerun {save})")
