"""The trace's visual channels: what rerun's and Foxglove's own MCAP readers draw, with no InK code.

InK's JSON channels (:mod:`ink.trace.messages`) are the record; both tools show them only as raw
messages. So the writer derives, from each message it records, Foxglove's well-known Protobuf
messages beside them, which rerun's importer turns into its own entities and Foxglove's panels
draw (:class:`Visual`; ``python -m ink.run visual=false`` leaves them out):

| channel | Foxglove schema | rerun entity | what |
| --- | --- | --- | --- |
| ``/viz/map`` | ``RawImage`` | ``Image`` | the knowledge map over the true maze, a pixel a cell, north up, in the colours of InK's view; over it this goal's trail (light blue), the plan (black), start (green) and goal (gold); a new image when one of them changes, drawn at the next frame |
| ``/viz/body`` | ``PointCloud`` | ``Points3D`` | the body (blue) and the subgoal it drives to (purple) |
| ``/viz/pose`` | ``PoseInFrame`` | ``InstancePoses3D`` | the ant's torso pose |
| ``/viz/scene`` | ``SceneUpdate`` (JSON) | (Foxglove only) | walls as cubes, the unknown ones dark and low, the known ones red |
| ``/viz/events`` | ``Log`` | ``TextLog`` | every monitor event but ``reached``, at a fitting level (a bump, a stall, a timeout, a fall: warning; a failed low level: error; a righting: info), and each goal not reached |
| ``/viz/numbers`` | ``ink.Numbers`` (Protobuf) | fields by reflection | samples per goal (at each goal's end), belief-set size and expected cost (when the size changes): plots |
| ``/tf`` | ``FrameTransforms`` | ``Transform3D`` | frame ``maze`` (world units, y north, z up) in ``world`` |

Time: a message's log time is its env step in seconds (:data:`ink.trace.mcap_io.STEP_NS`), so
both tools' time axes count samples. The body moves in *frames*: one at the end of a subgoal's
execution once ``every`` samples have passed since the last, at every event but ``reached``, and
at a goal's end (every state is in ``/subgoal``; ``rerun-importer-ink`` draws them all). A message
costs about 50 bytes of the file whatever it holds, so that keeps the visual channels to under a
third of the trace: ``benchmarks/trace_cost.py`` measures it (docs/results.md, "Visual channels").
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ink.trace import numbers
from ink.trace.messages import EpisodeMsg, Event, KnowledgeUpdate, Subgoal, WorldMsg, walls_of
from ink.trace.picture import (EVENT_LEVELS, EVENT_NAMES, GOAL_C, PLAN_C, START_C, UNKNOWN_WALL_C, WALL_C,
                               knowledge_image)

FRAME = "maze"
IMAGE_FRAME = ""  # no 3D frame: rerun places an image in 3D only under a camera (pinhole), and a frame would leave the body undrawn too
TRAIL_C, BODY_C, SUBGOAL_C = (120, 170, 255), (0, 60, 255), (200, 90, 220)  # and the view's start, goal and plan colours
LEVELS = {"DEBUG": "Debug", "INFO": "Info", "WARN": "Warning", "ERROR": "Error"}  # Foxglove's LogLevel names


@dataclass
class Place:
    """Knowledge cells and recorded states -> world positions (``x``, ``y``; z up)."""

    size: float
    origin: np.ndarray
    grid: bool

    @classmethod
    def of(cls, world: WorldMsg) -> "Place":
        return cls(world.scale / world.resolution, np.asarray(world.origin, dtype=float), world.env == "grid")

    def centres(self, cells: Any) -> np.ndarray:
        return self.point(np.asarray(cells, dtype=float).reshape(-1, 2) + 0.5)

    def point(self, p: Any) -> np.ndarray:
        """Points in knowledge-cell units (a subgoal's ``target``; cell centres are ``(x + 0.5, y + 0.5)``)."""
        return self.origin + np.asarray(p, dtype=float).reshape(-1, 2) * self.size

    def aim(self, m: Subgoal) -> np.ndarray:
        """Where a subgoal's execution drove (``(1, 2)``): its ``target`` point (planner.subgoals=polyline),
        else its cell's centre (a cell that is not ``[x, y]``: the first cell's)."""
        if m.target is not None and len(m.target) == 2:
            return self.point([m.target])
        return self.centres([_pair(m.cell) or (0, 0)])

    def states(self, flat: list[float]) -> np.ndarray:
        p = np.asarray(flat[:len(flat) // 2 * 2], dtype=float).reshape(-1, 2)
        return self.centres(p) if self.grid else p  # the grid env's states are its cells


def cells_of(points: np.ndarray, place: Place) -> np.ndarray:
    """The knowledge cell ``[x, y]`` of each of ``points``."""
    return np.floor((points - place.origin) / place.size).astype(int)


@dataclass
class _State:
    place: Place
    walls: np.ndarray  # [y, x], the true walls
    knowledge: np.ndarray  # [y, x]: 0 unknown, 1 free, 2 wall
    goal: tuple[int, int] | None = None
    start: tuple[int, int] | None = None
    pending: list[np.ndarray] = field(default_factory=list)  # the states of the executions since the last frame
    executions: int = 0  # this goal's so far
    body: np.ndarray | None = None  # where the last state left the body
    last_samples: int = 0  # the last execution's states
    since_frame: int = 0  # samples since the last frame
    redraw: int = -1  # the step of a change to the map's picture (the map, the plan, the goal) not drawn yet; -1: none
    known_walls: np.ndarray | None = None  # the known walls the scene's cubes show
    framed: bool = True  # the last execution is drawn
    last: Subgoal | None = None
    orientation: list[float] | None = None
    belief_size: int | None = None  # the last one plotted
    passed: set[tuple[int, int]] = field(default_factory=set)  # the cells this goal's trajectory went through
    plan: list[list[int]] | None = None  # the latest plan (path planners), from where it was made to the goal


class Visual:
    """Writes the visual channels of one trace into the writer's Foxglove context; :meth:`take`
    is given every message the trace records, in order."""

    def __init__(self, context: Any, step_ns: int, every: int = 48) -> None:
        import foxglove
        from foxglove import channels as ch

        self.step_ns, self.every = step_ns, every
        # a channel is made at its first message: a channel's schema costs about 1.5 kB of the file
        self.map = _Lazy(lambda: ch.RawImageChannel("/viz/map", context=context))
        self.body = _Lazy(lambda: ch.PointCloudChannel("/viz/body", context=context))
        self.pose = _Lazy(lambda: ch.PoseInFrameChannel("/viz/pose", context=context))
        # Foxglove's 3D panel reads foxglove.SceneUpdate also as JSON; rerun does not draw scene
        # entities: JSON spares the 5.5 kB of its Protobuf schema (twice: the summary repeats it)
        self.scene = _Lazy(lambda: foxglove.Channel("/viz/scene", message_encoding="json", context=context,
                                                    schema=foxglove.Schema(name="foxglove.SceneUpdate", encoding="jsonschema",
                                                                           data=b'{"type":"object"}')))
        self.events = _Lazy(lambda: ch.LogChannel("/viz/events", context=context))
        self.tf = _Lazy(lambda: ch.FrameTransformsChannel("/tf", context=context))
        self.numbers = _Lazy(lambda: foxglove.Channel("/viz/numbers", message_encoding="protobuf", context=context,
                                                      schema=foxglove.Schema(name=numbers.NAME, encoding="protobuf",
                                                                             data=numbers.descriptor_set())))
        self._s: _State | None = None

    # -- the messages ---------------------------------------------------------------------------

    def take(self, msg: Any) -> None:
        s = self._s
        if isinstance(msg, WorldMsg):
            self._world(msg)
        elif s is None:
            return  # nothing to place it in (a trace without /world is refused by the reader anyway)
        elif isinstance(msg, KnowledgeUpdate):
            x, y = msg.cell if len(msg.cell) == 2 else (-1, -1)
            if 0 <= y < s.knowledge.shape[0] and 0 <= x < s.knowledge.shape[1]:
                s.knowledge[y, x] = 2 if msg.value == "wall" else 1
                s.redraw = msg.step
        else:
            if isinstance(msg, Subgoal):
                self._subgoal(msg)
            elif isinstance(msg, EpisodeMsg):
                self._episode(msg)

    def close(self) -> None:
        """Draws what is pending (a map change, an execution not framed yet)."""
        if self._s is not None:
            self._frame()  # (it draws the map when it frames)
            self._draw_map()
        for c in (self.map, self.body, self.pose, self.scene, self.events, self.tf, self.numbers):
            c.close()

    def _world(self, w: WorldMsg) -> None:
        from foxglove.messages import FrameTransform, FrameTransforms, Quaternion, Vector3

        walls, place = walls_of(w.walls), Place.of(w)
        if walls.ndim != 2 or not walls.size or not place.size > 0 or len(place.origin) != 2:
            self._s = None  # no maze to draw (a hand-made message): the trace's own channels still hold it
            return
        self._s = _State(place, walls, np.zeros(walls.shape, dtype=np.int8))
        self.tf.log(FrameTransforms(transforms=[FrameTransform(
            timestamp=self._time(w.step), parent_frame_id="world", child_frame_id=FRAME,
            translation=Vector3(x=0.0, y=0.0, z=0.0), rotation=Quaternion(x=0.0, y=0.0, z=0.0, w=1.0))]),
            log_time=w.step * self.step_ns)
        self._s.redraw = w.step

    def _episode(self, e: EpisodeMsg) -> None:
        s = self._s
        assert s is not None
        if e.outcome == "running":
            self._frame()
            s.goal, s.start = _pair(e.goal), _pair(e.start)
            s.pending, s.executions, s.since_frame, s.plan, s.redraw, s.passed = [], 0, 0, None, e.step, set()
            return
        if s.since_frame >= self.every // 2:  # the goal's last samples (a few more are not worth a frame)
            self._frame()
        level = "INFO" if e.outcome == "reached" else ("ERROR" if e.outcome in ("failed", "error") else "WARN")
        why = f": {e.message}" if e.message else ""
        if s.belief_size is not None:
            s.belief_size = None  # the next goal's first belief set is plotted
        if e.outcome != "reached":  # a reached goal is in /viz/numbers (each message costs about 50 bytes of the trace)
            self._log(e.step, level, f"goal {e.goal_index} {tuple(e.start)}->{tuple(e.goal)} {e.outcome}: {e.samples} samples{why}")
        self._numbers(e.step, goal=e.goal_index, samples_per_goal=e.samples)

    def _subgoal(self, m: Subgoal) -> None:
        s = self._s
        assert s is not None
        points = s.place.states(m.positions) if m.positions else np.zeros((0, 2))
        s.executions += 1
        s.last_samples = len(points)
        if len(points):
            s.pending.append(points)
            s.body = points[-1]
        s.since_frame += len(points)
        s.last, s.framed = m, False
        if m.orientation and len(m.orientation) % 4 == 0:
            s.orientation = m.orientation[-4:]
        if m.path:
            s.plan, s.redraw = [c for c in m.path if len(c) == 2], m.step
        n = max(len(points), 1)
        for e in m.events:
            if e.kind == Event.REACHED:
                continue
            at = e.at if 0 <= e.at < n else n - 1
            self._log(m.step + 1 + at, EVENT_LEVELS.get(e.kind, "INFO"),
                      f"{EVENT_NAMES.get(e.kind, str(e.kind))} at {tuple(e.cell)}")
        ended = m.events[-1].kind if m.events else Event.REACHED
        if s.since_frame >= self.every or ended != Event.REACHED or len(m.events) > 1:
            self._frame()
        elif s.executions == 1 and s.redraw >= 0:
            self._draw_map()  # a goal's start, its plan: the map shows them at once

    # -- drawing --------------------------------------------------------------------------------

    def _time(self, step: int) -> Any:
        from foxglove.messages import Timestamp

        return Timestamp(sec=int(step) * self.step_ns // 1_000_000_000, nsec=int(step) * self.step_ns % 1_000_000_000)

    def _draw_map(self) -> None:
        from foxglove.messages import RawImage

        s = self._s
        if s is None or s.redraw < 0:
            return
        step, s.redraw = s.redraw, -1
        img = knowledge_image(s.knowledge, s.walls)[..., :3]
        h, w = img.shape[:2]
        for cells, colour in ((list(s.passed), TRAIL_C), (s.plan or [], PLAN_C),
                              ([s.start] if s.start else [], START_C), ([s.goal] if s.goal else [], GOAL_C)):
            if cells:  # painted in this order: the plan over the trail, start and goal over both
                xy = np.asarray(cells, dtype=int).reshape(-1, 2)
                xy = xy[(xy[:, 0] >= 0) & (xy[:, 0] < w) & (xy[:, 1] >= 0) & (xy[:, 1] < h)]
                img[xy[:, 1], xy[:, 0]] = colour[:3]
        img = np.ascontiguousarray(img[::-1])  # top row first: north up
        self.map.log(RawImage(timestamp=self._time(step), frame_id=IMAGE_FRAME, width=w, height=h, encoding="rgb8",
                              step=3 * w, data=img.tobytes()), log_time=step * self.step_ns)
        walls = s.knowledge == 2
        if s.known_walls is None or (walls != s.known_walls).any():
            self._scene_walls(step, first=s.known_walls is None)
            s.known_walls = walls

    def _frame(self) -> None:
        """The body and the goal's trajectory so far, at the end of the last execution."""
        from foxglove.messages import Pose, PoseInFrame, Quaternion, Vector3

        s = self._s
        if s is None or s.framed or s.last is None:
            return
        s.framed, s.since_frame = True, 0
        new, s.pending = s.pending, []
        passed = {(int(x), int(y)) for x, y in cells_of(np.concatenate(new), s.place)} if new else set()
        if not passed <= s.passed:
            s.passed |= passed
            s.redraw = s.last.step
        self._draw_map()
        m = s.last
        if s.body is None:
            return
        step = m.step + s.last_samples
        t, ns = self._time(step), step * self.step_ns
        points = np.stack([s.body, s.place.aim(m)[0]])
        rgb = np.array([BODY_C, SUBGOAL_C], dtype=np.uint8)
        self.body.log(_cloud(points, rgb, t), log_time=ns)
        if s.orientation is not None:  # the ant's torso (the point body: the trajectory's end)
            qw, qx, qy, qz = s.orientation  # MuJoCo's order
            x, y = s.body
            self.pose.log(PoseInFrame(timestamp=t, frame_id=FRAME, pose=Pose(
                position=Vector3(x=float(x), y=float(y), z=0.0),
                orientation=Quaternion(x=float(qx), y=float(qy), z=float(qz), w=float(qw)))), log_time=ns)
        if m.belief_size is not None and m.belief_size != s.belief_size:
            s.belief_size = m.belief_size
            self._numbers(step, goal=m.goal_index, belief_size=m.belief_size, expected_cost=m.expected_cost)

    def _scene_walls(self, step: int, first: bool) -> None:
        """The walls as cubes, a cube a run along a row: the unknown ones (dark, low) once, the known
        ones (red, higher: drawn over the unknown) each time they change."""
        s = self._s
        assert s is not None
        known = s.walls & (s.knowledge == 2)
        parts = [("walls_known", known, WALL_C, 0.6)]
        if first:
            parts.append(("walls_unknown", s.walls & ~known, UNKNOWN_WALL_C[:3] + (120,), 0.3))
        size, (ox, oy) = s.place.size, s.place.origin
        entities = []
        for name, mask, colour, height in parts:
            rgba = _rgba(colour)
            cubes = [{"pose": _pose((ox + (x + n / 2) * size, oy + (y + 0.5) * size), height * size / 2),
                      "size": {"x": n * size, "y": size, "z": height * size}, "color": rgba} for x, y, n in runs(mask)]
            entities.append(self._entity(step, name, cubes=cubes))
        self._scene(step, entities)

    def _entity(self, step: int, name: str, **primitives: Any) -> dict:
        t = self._time(step)
        return {"timestamp": {"sec": t.sec, "nsec": t.nsec}, "frame_id": FRAME, "id": name, "frame_locked": False, **primitives}

    def _scene(self, step: int, entities: list[dict]) -> None:
        self.scene.log(json.dumps({"deletions": [], "entities": entities}, separators=(",", ":")).encode(),
                       log_time=step * self.step_ns)

    def _log(self, step: int, level: str, text: str) -> None:
        from foxglove.messages import Log, LogLevel

        self.events.log(Log(timestamp=self._time(step), level=getattr(LogLevel, LEVELS[level]), message=text, name="ink"),
                        log_time=step * self.step_ns)

    def _numbers(self, step: int, **values: float | int | None) -> None:
        self.numbers.log(numbers.encode(**values), log_time=step * self.step_ns)


def _rgba(c: tuple) -> dict:
    """A colour (0-255, alpha 255 unless given) as Foxglove's Color (0-1)."""
    return {"r": round(c[0] / 255, 3), "g": round(c[1] / 255, 3), "b": round(c[2] / 255, 3),
            "a": round((c[3] if len(c) > 3 else 255) / 255, 3)}


def _pose(xy: Any, z: float) -> dict:
    return {"position": {"x": round(float(xy[0]), 4), "y": round(float(xy[1]), 4), "z": round(z, 4)},
            "orientation": {"x": 0, "y": 0, "z": 0, "w": 1}}


def _pair(v: list) -> tuple[int, int] | None:
    """A cell ``[x, y]`` as a tuple; None for a list that is not one (a trace's messages are checked by
    type, not by length: a visual channel draws what it can and never stops the record)."""
    return (int(v[0]), int(v[1])) if len(v) == 2 else None


def runs(mask: np.ndarray) -> list[tuple[int, int, int]]:
    """The runs of true cells along each row of ``mask[y, x]``: (x of the first, y, length)."""
    d = np.diff(np.pad(mask.astype(np.int8), ((0, 0), (1, 1))), axis=1)
    starts, ends = np.argwhere(d == 1), np.argwhere(d == -1)  # row-major: the k-th start and end are one run's
    return [(int(x0), int(y), int(x1 - x0)) for (y, x0), (_, x1) in zip(starts, ends)]


class _Lazy:
    """A channel made at its first message."""

    def __init__(self, make: Any) -> None:
        self.make, self.channel = make, None

    def log(self, *args: Any, **kwargs: Any) -> None:
        if self.channel is None:
            self.channel = self.make()
        self.channel.log(*args, **kwargs)

    def close(self) -> None:
        if self.channel is not None:
            self.channel.close()


def _cloud(points: np.ndarray, rgb: np.ndarray, timestamp: Any) -> Any:
    """A ``PointCloud`` of 2D world points at z = 0, one colour each (float32 x, y, z, then red,
    green, blue, alpha bytes: 16 bytes a point)."""
    from foxglove.messages import PackedElementField, PackedElementFieldNumericType as T, PointCloud, Pose, Quaternion, Vector3

    data = np.zeros(len(points), dtype=[("xyz", "<f4", (3,)), ("rgba", "u1", (4,))])
    data["xyz"][:, :2] = points
    data["rgba"][:, :3], data["rgba"][:, 3] = rgb, 255
    fields = [PackedElementField(name=n, offset=o, type=T.Float32) for n, o in (("x", 0), ("y", 4), ("z", 8))]
    fields += [PackedElementField(name=n, offset=12 + i, type=T.Uint8) for i, n in enumerate(("red", "green", "blue", "alpha"))]
    return PointCloud(timestamp=timestamp, frame_id=FRAME, pose=Pose(position=Vector3(x=0.0, y=0.0, z=0.0),
                                                                     orientation=Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)),
                      point_stride=16, fields=fields, data=data.tobytes())
