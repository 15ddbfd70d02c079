"""Offline re-evaluation of planners on recorded runs (``python -m replay compare``).

- **recorded**: what the run did (outcome, steps, samples, bumps per goal).
- **open loop**: at every recorded decision, each candidate planner gets the knowledge map, cell
  and goal the recorded planner had (the map rebuilt from the trace; incremental planners receive
  the same updates in the same order) and its choice is compared with the recorded one:
  agreement, first divergence, planning seconds, its expected-cost estimate.
- **closed loop**: each candidate drives a re-simulation of each recorded goal from its recorded
  start and initial knowledge, in the recorded world (``/world``): the grid env on grid traces,
  the maze's symbolic abstraction (high-level steps and bumps) on continuous ones, or with
  ``lowlevel=True`` the real env and the run's low level (samples). On grid traces whose planner
  used a prior belief set, rows carry C*, the exact optimum's expected steps over that set (an
  average over its worlds: one world's run can take fewer), where it is computable.

The report over these rows (groups, agreement over decisions, paired differences with 95%
bootstrap intervals, the plot) is :mod:`replay.report`. The fields of ``--out``'s rows are
documented in docs/replay.md and kept stable.
"""

from __future__ import annotations

import contextlib

import json
import time
from dataclasses import asdict, dataclass, field
from typing import Any, Iterator

import numpy as np
from omegaconf import OmegaConf

from ink.loop.agent import Agent
from ink.lowlevel.monitor import Event
from ink.planners.base import Executed, NoPathError, check_decision, notify
from ink.trace import Subgoal
from replay.rebuild import Recorded, check_lowlevel, make_planner_for

MODES = ("open_loop", "closed_loop")
#: options that differ between runs without being an experiment's setting
NOT_OPTIONS = ("logs_dir", "trace_name", "rrd")
METRICS = ("steps", "samples")  # the paired metrics


@dataclass(slots=True)  # a corpus's parent holds tens of thousands of these
class Row:
    """One goal of one trace, for one planner in one mode (``--out`` holds a list of these; fields:
    docs/replay.md)."""

    trace: str
    world: str  # the layout's name
    goal_index: int | None  # None on an error row
    planner: str  # the candidate (the recorded planner on a recorded row)
    mode: str  # recorded | open_loop | closed_loop
    decisions: int | None = None  # open loop: recorded decisions re-decided
    agreement: float | None = None  # 0..1, agreed / decisions
    first_divergence: dict | None = None  # step, index, cell, recorded, candidate
    seconds_per_decision: float | None = None
    expected_cost_mean: float | None = None
    outcome: str | None = None
    steps: int | None = None
    samples: int | None = None  # env steps; None on the symbolic abstraction of a continuous run
    bumps: int | None = None
    cstar: float | None = None  # the exact optimum's expected steps over the run's prior (grid traces)
    error: str | None = None  # the candidate failed on this trace in this mode: the error's line
    env: str = ""  # grid, pointenv, pointmaze, antmaze
    recorded_planner: str = ""  # the planner that made the trace
    agreed: int | None = None  # open loop: decisions where the candidate chose the recorded subgoal
    options: dict[str, Any] = field(default_factory=dict)  # the options that vary over the compared traces
    bump_cells: list | None = None  # closed loop: the cells it bumped into, in order
    candidate_options: list[str] = field(default_factory=list)  # the --set overrides the candidate ran with
    #: closed loop: where it ran: "grid" (the grid env), "abstraction" (a continuous run's maze as a
    #: grid: steps and bumps) or "env" (the real env and the run's low level: samples too)
    sim: str | None = None


def _row(rec: Recorded, options: dict[str, Any], goal_index: int | None, planner: str, mode: str, **values: Any) -> Row:
    return Row(rec.path, rec.world.layout_name, goal_index, planner, mode, env=rec.world.env,
               recorded_planner=rec.planner_name, options=options, **values)


def bump_cells(steps: list[Any]) -> list[list[int]]:
    """The cells of the bumps reported in these ``/subgoal`` records (other messages skipped)."""
    return [list(e.cell) for m in steps if isinstance(m, Subgoal) for e in m.events if e.kind == Event.BUMP]


def _flat(node: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(node, dict):
        out: dict[str, Any] = {}
        for k, v in node.items():
            out.update(_flat(v, f"{prefix}{k}."))
        return out
    return {prefix[:-1]: node}


def flat_config(config: Any) -> dict[str, Any]:
    """A run's config as dotted keys and plain values (``{"planner.name": "bwts", "seed": 3, ...}``)."""
    return _flat(OmegaConf.to_container(config, resolve=True))


def varying_options(flats: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """For each run's config (:func:`flat_config`), the options (dotted keys) whose values differ
    between the runs: a sweep's overrides (``seed``, ``planner.name``, ``env.layout``, ...). A
    group's own keys (``planner.iterations``) count only among the runs of the same option of that
    group (``planner.name``): BWTS's keys are not a D* run's setting."""
    keys = sorted({k for f in flats for k in f if not k.startswith(NOT_OPTIONS)})

    def scope(f: dict[str, Any], key: str) -> tuple[str, Any]:
        """Where ``key``'s values are compared: among every run, or a group's own key among the runs
        of the same option of that group."""
        group = key.split(".")[0]
        if group in ("planner", "env", "lowlevel") and key != f"{group}.name":
            return key, f.get(f"{group}.name")
        return key, None

    seen: dict[tuple[str, Any], set[str]] = {}  # one pass: linear in runs x keys
    for f in flats:
        for k in keys:
            seen.setdefault(scope(f, k), set()).add(json.dumps(f.get(k), sort_keys=True))
    return [{k: f.get(k) for k in keys if k in f and len(seen[scope(f, k)]) > 1} for f in flats]


def recorded_rows(rec: Recorded, options: dict[str, Any] | None = None) -> list[Row]:
    rows = []
    for ep in rec.finished:
        cells = bump_cells(ep.decisions)
        rows.append(_row(rec, options or {}, ep.goal_index, rec.planner_name, "recorded", outcome=ep.end.outcome,
                         steps=ep.end.steps, samples=ep.end.samples, bumps=len(cells), bump_cells=cells))
    return rows


def open_loop(rec: Recorded, name: str, overrides: list[str], options: dict[str, Any] | None = None) -> list[Row]:
    planner = make_planner_for(rec, name, overrides, tuple(rec.world.start), tuple(rec.world.goal))
    per: dict[int, dict[str, Any]] = {}
    current = None
    for ep, d, knowledge in rec.maps_at_decisions():
        if not ep.finished:
            continue
        if ep is not current:
            current = ep
            planner.reset(knowledge, ep.start, ep.goal)
            per[ep.goal_index] = {"n": 0, "agree": 0, "first": None, "seconds": 0.0, "costs": []}
        if d.from_cell == d.cell:  # the goal's last leg again, in the goal cell (an env's own success test): no planner's choice
            continue
        acc = per[ep.goal_index]
        t0 = time.perf_counter()
        try:
            choice = planner.decide(knowledge, tuple(d.from_cell))
            check_decision(name, knowledge, tuple(d.from_cell), choice)  # a broken plug-in fails its row
            cell, cost = list(choice.subgoal), choice.expected_cost
            # the recorded execution is what happened next: where it left the agent, what the monitor saw
            notify(planner, Executed.of(choice.subgoal, d.end_cell, d.events))
        except NoPathError:
            cell, cost = None, None
        acc["seconds"] += time.perf_counter() - t0
        acc["n"] += 1
        if cost is not None:
            acc["costs"].append(cost)
        if cell == d.cell:
            acc["agree"] += 1
        elif acc["first"] is None:
            acc["first"] = {"step": d.step, "index": d.index, "cell": d.from_cell, "recorded": d.cell, "candidate": cell}
    return [_row(rec, options or {}, g, name, "open_loop", decisions=a["n"],
                 agreement=a["agree"] / a["n"] if a["n"] else None, first_divergence=a["first"],
                 seconds_per_decision=a["seconds"] / a["n"] if a["n"] else None,
                 expected_cost_mean=float(np.mean(a["costs"])) if a["costs"] else None, agreed=a["agree"],
                 candidate_options=list(overrides))
            for g, a in per.items()]


def closed_loop(rec: Recorded, name: str, overrides: list[str], lowlevel: bool = False,
                paths: dict | None = None, options: dict[str, Any] | None = None,
                messages: dict | None = None) -> list[Row]:
    """``paths`` (if given) collects each run's cells and bump cells per (planner, goal index), for
    the view; ``messages`` each goal's trace messages per goal index."""
    planner = make_planner_for(rec, name, overrides, tuple(rec.world.start), tuple(rec.world.goal))
    env, ll, step_cap, continuous, seed = _sim(rec, lowlevel)
    cstar = _cstar(rec)
    rows = []
    obs, at = None, None  # the body as the last goal of this re-run left it, and the cell it reached
    for ep in rec.finished:
        msgs: list[Any] = []
        agent = Agent(env, planner, ll, ep.initial.copy(), msgs.append, step_cap)
        if obs is None or at != tuple(ep.start):
            # the first goal as the run began (the env seeded as it was); a goal whose start this re-run
            # did not reach, from its recorded start
            obs, _ = env.reset(seed=seed if ep is rec.episodes[0] else None, options={"start": ep.start, "goal": ep.goal})
        # else the body goes on from where the last goal left it, as in the run (ink.record.execute
        # resets the env once): a reset between goals would place it at the cell's centre, at rest
        obs, r = agent.run_goal(obs, ep.goal, ep.goal_index)
        at = tuple(ep.goal) if r.reached else None
        if messages is not None:
            messages[ep.goal_index] = msgs
        cells = bump_cells(msgs)
        rows.append(_row(rec, options or {}, ep.goal_index, name, "closed_loop", outcome=r.outcome, steps=r.steps,
                         samples=r.samples if (lowlevel or not continuous) else None, bumps=len(cells), cstar=cstar,
                         bump_cells=cells, candidate_options=list(overrides),
                         sim="env" if lowlevel and continuous else "abstraction" if continuous else "grid"))
        if paths is not None:
            paths[(name, ep.goal_index)] = (r.path, cells)
    return rows


def _sim(rec: Recorded, lowlevel: bool) -> tuple[Any, Any, int | None, bool, int | None]:
    """The env to re-simulate in (the recorded world's grid, or the real env with a fresh low
    level seeded as the run's), its low level, the step cap, whether the run was continuous, and
    the env seed."""
    from ink.build import build
    from ink.envs.gridworld import GridEnv
    from ink.lowlevel.discrete import DiscreteMove

    continuous = rec.world.env != "grid"
    step_cap = rec.config.get("step_cap")
    if lowlevel and continuous:
        check_lowlevel(rec)  # the run's low level, or what to install
        run = build(rec.config, rec.layout)
        return run.env, run.lowlevel, step_cap, True, run.seeds.env
    grid = GridEnv(rec.true_walls, tuple(rec.world.start), tuple(rec.world.goal))
    return grid, DiscreteMove(), step_cap, continuous, None


def _cstar(rec: Recorded) -> float | None:
    """C* over the run's prior belief set (grid traces whose planner had one), if the solver finishes."""
    belief = rec.config.planner.get("belief")
    if rec.world.env != "grid" or not belief:
        return None
    from ink.envs.priors import named_belief
    from ink.planners.exact import BudgetExceeded, ExactSolver

    b = named_belief(str(belief), rec.shape, tuple(rec.world.start), tuple(rec.world.goal))
    try:
        return float(ExactSolver(b, tuple(rec.world.goal), node_budget=200_000).value(tuple(rec.world.start)))
    except BudgetExceeded:
        return None


def candidate_overrides(items: list[str], planners: list[str]) -> dict[str, list[str]]:
    """``--set`` items as each candidate's ``planner.KEY=VALUE`` overrides, checked before any work:
    ``PLANNER.KEY=VALUE`` for one candidate, ``planner.KEY=VALUE`` for all; an item that applies to no
    candidate, a key a candidate does not have or a bad value is a :class:`ConfigError` (a row
    must never name a setting that did not run). Unknown candidate names are one too."""
    from ink.compose import compose, parse_overrides, planner_names
    from ink.config import ConfigError, validate
    from ink.plugins import PluginError, is_map_planner, map_planners

    try:
        unknown = [p for p in planners if not is_map_planner(p)]
    except PluginError as exc:  # a module:Class path that does not import
        raise ConfigError(f"--planners: {exc}") from None
    if unknown:
        other = sorted(planner_names() - set(map_planners()))
        raise ConfigError(f"--planners {' '.join(unknown)}: not a planner that re-plans on the knowledge map; choose "
                          f"from {', '.join(map_planners())} or give a module:Class path" +
                          (f" ({', '.join(other)} plan otherwise)" if other else ""))
    for item in items:  # the forms only this command refuses; parse_overrides maps them to the candidates
        key, sep, _ = item.partition("=")
        head, dot, rest = key.partition(".")
        if not sep or not dot or not rest:
            raise ConfigError(f"--set {item!r}: expected PLANNER.KEY=VALUE (e.g. bwts.iterations=2000) or "
                              "planner.KEY=VALUE (every candidate)")
        if head != "planner" and head not in planner_names() and head not in planners:
            raise ConfigError(f"--set {item!r}: {head!r} is not a planner; use PLANNER.KEY=VALUE with PLANNER one of "
                              f"{', '.join(planners)}, or planner.KEY=VALUE")
        if head != "planner" and head not in planners:
            raise ConfigError(f"--set {item!r}: {head} is not a candidate (--planners {' '.join(planners)})")
    out = parse_overrides(items, planners)  # planner.KEY=VALUE goes to every candidate as it is
    for p, extra in out.items():  # a key the candidate lacks or a bad value fails here, in one line
        if extra:
            try:
                validate(compose([f"planner={p}", *extra]))
            except Exception as exc:  # noqa: BLE001 - Hydra's and the schema's errors alike
                from ink.compose import user_error

                raise ConfigError(f"--set for {p}: {user_error(exc)}") from None
    return out


class TimeLimit(RuntimeError):
    """A candidate ran past ``--time-limit`` on one trace (a planner that never returns)."""


@contextlib.contextmanager
def time_limit(seconds: float | None, what: str) -> Iterator[None]:
    """Raise :class:`TimeLimit` in the block after ``seconds`` of wall time (SIGALRM: the main
    thread only; elsewhere, or with None, no limit)."""
    import signal
    import threading

    if not seconds or threading.current_thread() is not threading.main_thread():
        yield
        return

    def expire(_signum: int, frame: Any) -> None:
        while frame is not None:  # never inside an import: a module cut half-way (torch) breaks every later row
            if frame.f_code.co_filename.startswith("<frozen importlib"):
                signal.setitimer(signal.ITIMER_REAL, 0.2)
                return
            frame = frame.f_back
        raise TimeLimit(f"{what} took longer than --time-limit {seconds:g} s")

    old = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def trace_rows(rec: Recorded, planners: list[str], overrides: dict[str, list[str]], modes=MODES,
               lowlevel: bool = False, paths: dict | None = None, seconds: float | None = None,
               options: dict[str, Any] | None = None) -> list[Row]:
    """One trace's rows: its recorded goals, then every candidate in every mode, then (in closed
    loop) the recorded planner re-run as recorded (no ``--set``) where it is not a candidate
    already: the paired differences compare each candidate with it in the same mode, like with
    like. A candidate that raises, breaks the planner interface or runs past ``seconds`` gets a
    FAILED row; the others stand."""
    opts = options or {}
    jobs = [(p, m, overrides.get(p, [])) for p in planners for m in modes]
    if baseline_left_out(rec, planners, modes) is None and "closed_loop" in modes and (
            rec.planner_name not in planners or overrides.get(rec.planner_name)):
        jobs.append((rec.planner_name, "closed_loop", []))
    rows = recorded_rows(rec, opts)
    for p, mode, extra in jobs:
        try:
            with time_limit(seconds, f"{p} ({mode.replace('_', ' ')})"):
                if mode == "open_loop":
                    rows += open_loop(rec, p, extra, opts)
                else:
                    rows += closed_loop(rec, p, extra, lowlevel,
                                        None if paths is None or extra != overrides.get(p, []) else paths, opts)
        except Exception as exc:  # noqa: BLE001 - one candidate's failure is its row; the others go on
            rows.append(_row(rec, opts, None, p, mode, error=error_line(exc), candidate_options=list(extra)))
    return rows


def baseline_left_out(rec: Recorded, planners: list[str], modes) -> str | None:
    """Why the recorded planner's own closed-loop re-run is left out of a trace's rows (a planner
    that does not plan on the knowledge map, SoRB's kind, cannot re-plan it), or None."""
    from ink.plugins import registered

    found = registered().get(rec.planner_name)
    if "closed_loop" not in modes or rec.planner_name in planners or found is None or found.plugin.build is not None:
        return None  # a map planner; or one not installed here (or a module path): its FAILED row says what to do
    return (f"note: {rec.path} was recorded by planner={rec.planner_name}, which does not plan on the knowledge map: "
            "its own re-run is left out, and the candidates' closed-loop rows stand unpaired")


def compare(records: list[Recorded], planners: list[str], overrides: dict[str, list[str]], modes=MODES,
            lowlevel: bool = False, progress: bool = True, paths: dict | None = None,
            seconds: float | None = None) -> list[Row]:
    """The rows of every trace (:func:`trace_rows`), in this process, over records already read
    (``paths``, if given, collects each trace's closed-loop paths: ``paths[trace][(planner, goal)]``).
    Over a corpus on disk, :func:`compare_paths` reads one trace at a time, on as many cores as asked."""
    from tqdm import tqdm

    rows: list[Row] = []
    for rec, opts in zip(tqdm(records, desc="replay compare", unit="trace", leave=False, disable=not progress),
                         varying_options([flat_config(r.config) for r in records])):
        rows += trace_rows(rec, planners, overrides, modes, lowlevel,
                           None if paths is None else paths.setdefault(rec.path, {}), seconds, opts)
    return rows


@dataclass
class Compared:
    """What :func:`compare_paths` found: the rows, each trace's warnings, the traces that could not
    be read, and (``view``) each trace's closed-loop paths."""

    rows: list[Row]
    warnings: list[str]
    unreadable: list[str]  # 'PATH: why', one per trace a worker could not read
    paths: dict[str, dict] = field(default_factory=dict)


def compare_task(item: dict[str, Any], planners: list[str], overrides: dict[str, list[str]], modes: list[str],
                 lowlevel: bool = False, seconds: float | None = None, view: bool = False) -> dict[str, Any]:
    """One trace of :func:`compare_paths`, as :mod:`replay.shards` runs it: read it, make its rows,
    give them as plain JSON (``item``: its ``path`` and its ``options`` over the whole corpus)."""
    from ink.config import ConfigError
    from ink.trace import TraceError
    from replay.rebuild import load

    try:
        rec = load(item["path"])
    except (TraceError, ConfigError) as exc:
        return {"path": item["path"], "error": str(exc)}
    if not rec.episodes:  # nothing comparable: not a trace whose rows agree
        return {"path": item["path"], "error": "; ".join(w.removeprefix("warning: ") for w in rec.warnings())
                or f"{item['path']}: the trace holds no goal: nothing to compare"}
    paths: dict | None = {} if view else None
    rows = trace_rows(rec, planners, overrides, modes, lowlevel, paths, seconds, item["options"])
    note = baseline_left_out(rec, planners, modes)
    return {"path": item["path"], "rows": rows_json(rows), "warnings": rec.warnings() + ([note] if note else []),
            "paths": [[p, g, [list(c) for c in cells], bumps] for (p, g), (cells, bumps) in (paths or {}).items()]}


def compare_paths(paths: list[str], planners: list[str], overrides: dict[str, list[str]], configs: list[dict[str, Any]],
                  modes=MODES, lowlevel: bool = False, seconds: float | None = None, view: bool = False,
                  spread: Any = None) -> Compared:
    """The rows of every trace on disk, one trace at a time in each worker, spread over processes
    or a launcher's jobs as ``spread`` says (:class:`replay.shards.Spread`; default: this process);
    ``configs``: each trace's recorded config (:func:`flat_config`; the varying options are over all of them). The
    rows are the same however they are spread, in the traces' order."""
    from replay.shards import Spread, each

    items = [{"path": str(p), "options": o} for p, o in zip(paths, varying_options(configs))]
    common = {"planners": list(planners), "overrides": overrides, "modes": list(modes), "lowlevel": lowlevel,
              "seconds": seconds, "view": view}
    out = Compared([], [], [])
    for item, res in zip(items, each("replay.compare:compare_task", items, common, spread or Spread(), "replay compare")):
        if "error" in res:
            out.unreadable.append(res["error"])
            continue
        for d in res["rows"]:
            d["options"] = item["options"]  # one dict per trace, not a copy per row
            out.rows.append(Row(**d))
        out.warnings += res["warnings"]
        if view:
            out.paths[res["path"]] = {(p, g): (cells, bumps) for p, g, cells, bumps in res["paths"]}
    return out


def error_line(exc: BaseException) -> str:
    """An exception in one line: its type and the first line of its message."""
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__


def errors(rows: list[Row]) -> list[Row]:
    return [r for r in rows if r.error is not None]


def rows_json(rows: list[Row]) -> list[dict[str, Any]]:
    return [asdict(r) for r in rows]


__all__ = ["METRICS", "MODES", "Compared", "Row", "candidate_overrides", "closed_loop", "compare", "compare_paths",
           "compare_task", "error_line", "errors", "flat_config", "open_loop", "recorded_rows", "rows_json", "trace_rows",
           "varying_options"]
