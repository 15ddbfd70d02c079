"""The ant's recovery from a fall: the monitor's hand-over (fell / righted events, failure only when
righting fails), the tipping states and the righting arena, the trace's events."""

from pathlib import Path

import msgspec
import numpy as np
import pytest

from ink.core.grid import GridMap
from ink.envs.layouts import parse_layout
from ink.envs.pointenv import PointEnv
from ink.loop.agent import Agent
from ink.lowlevel.continuous import MonitoredExecutor, ScriptedController
from ink.planners import make_planner
from ink.trace.messages import ENDINGS, Event, MonitorEvent

OPEN = """
.....
.....
"""


class Tipping(PointEnv):
    """A point env with a body that tips over at step ``tip_at`` and stands only while a recovery
    works on it: ``up`` plays the ant's up-z. The point env's own failure (``failed``) is the
    fallen body, as the ant's is: the monitor must not consult it while the recovery has the body."""

    def __init__(self, *args, tip_at=4, **kwargs):
        super().__init__(*args, **kwargs)
        self.tip_at, self.n, self.up = tip_at, 0, 1.0

    def step(self, action):
        self.n += 1
        if self.n == self.tip_at:
            self.up = 0.25
        return super().step(action)

    def failed(self, obs):
        return self.up < 0.0


class Lift:
    """A recovery that raises the body's up-z by ``rate`` each step it acts (0: it never gets up)."""

    def __init__(self, env, rate=0.1, limit=50, hold=3):
        self.env, self.rate, self.limit, self.hold = env, rate, limit, hold
        self.acted = 0

    def tipped(self, obs):
        return self.env.up < 0.5

    def standing(self, obs):
        return self.env.up >= 0.8

    def start(self, obs):
        pass

    def act(self, obs):
        self.acted += 1
        self.env.up = min(1.0, self.env.up + self.rate) if self.rate else -0.5  # no lift: it rolls onto its back
        return np.zeros(2)


class WithRecovery(ScriptedController):
    def __init__(self, recovery):
        super().__init__()
        self.recovery = recovery


def run_goal(rate, limit=50, hold=3, tip_at=4):
    env = Tipping(parse_layout(OPEN), resize=2, noise=0.0, substeps=10, tip_at=tip_at)
    obs, _ = env.reset(options={"start": (0, 0), "goal": (4, 1)})
    lift = Lift(env, rate, limit, hold)
    ex = MonitoredExecutor(WithRecovery(lift), radius=0.25, stall_steps=30, budget=200, min_progress=0.02)
    events = []
    agent = Agent(env, make_planner("dstar"), ex, GridMap.unknown(env.grid_shape),
                  emit=lambda m: events.extend(getattr(m, "events", [])))
    _, result = agent.run_goal(obs, (4, 1))
    return result, lift, events


def test_a_fall_is_righted_and_the_run_goes_on_to_its_goal():
    result, lift, events = run_goal(rate=0.125)
    kinds = [e.kind for e in events]
    assert result.outcome == "reached"
    assert kinds.count(Event.FELL) == 1 and kinds.count(Event.RIGHTED) == 1
    fell, righted = events[kinds.index(Event.FELL)], events[kinds.index(Event.RIGHTED)]
    # from 0.25 by 0.125 a step the body stands (>= 0.8) after 5 recovery steps and has stood 3
    # steps in a row after 7: righted 7 states after the fall, in the same execution
    assert righted.at - fell.at == 7 and lift.acted == 7
    assert kinds.index(Event.RIGHTED) == kinds.index(Event.FELL) + 1
    assert kinds[kinds.index(Event.RIGHTED) + 1:].count(Event.REACHED) >= 2, "the walker walked on to the goal"
    every_execution_ends_once = [e for e in events if e.kind in ENDINGS]
    assert all(e.at == -1 for e in every_execution_ends_once)


def test_a_fall_that_is_not_righted_ends_the_goal_failed_after_the_limit():
    result, lift, events = run_goal(rate=0.0, limit=25)
    kinds = [e.kind for e in events]
    assert result.outcome == "failed"
    assert Event.FELL in kinds and Event.RIGHTED not in kinds and kinds[-1] == Event.FAILED
    assert lift.acted == 25, "the recovery had the body for its whole limit, although the body was past failed()"


def test_without_a_recovery_a_fall_ends_the_goal_at_once():
    env = Tipping(parse_layout(OPEN), resize=2, noise=0.0, substeps=10, tip_at=4)
    env.failed = lambda obs: env.up < 0.5  # type: ignore[method-assign]
    obs, _ = env.reset(options={"start": (0, 0), "goal": (4, 1)})
    env.n = 0  # (the reset's own steps do not count)
    ex = MonitoredExecutor(ScriptedController(), radius=0.25, stall_steps=30, budget=200, min_progress=0.02)
    _, result = Agent(env, make_planner("dstar"), ex, GridMap.unknown(env.grid_shape)).run_goal(obs, (4, 1))
    assert result.outcome == "failed" and result.samples == env.n <= 4 + 1  # noticed at the tip or the step after


def test_events_keep_their_old_encoding_and_a_fall_its_state():
    assert msgspec.json.decode(b'["bump", [0, 1]]', type=MonitorEvent) == MonitorEvent(Event.BUMP, (0, 1))
    fell = MonitorEvent(Event.FELL, (2, 3), 212)
    assert msgspec.json.decode(msgspec.json.encode(fell), type=MonitorEvent) == fell


@pytest.fixture(scope="module")
def tips(tmp_path_factory):
    from ink.lowlevel.tipping import collect

    path = tmp_path_factory.mktemp("tips") / "tips.npz"
    collect(6, seed=0, progress=False).save(path)  # 18 states on seed 0 (up to 3 a tip), two of them held out
    return path


def test_tipping_states_are_tipped_and_the_held_out_ones_are_apart(tips):
    from ink.config import TrainConfig
    from ink.envs.mujoco import torso_up_z
    from ink.lowlevel.arenas import RightingArena
    from ink.lowlevel.tipping import Tips

    t = Tips.load(tips)
    assert len(t) >= 12 and set(t.layout.tolist()) == {0, 1}
    ups = torso_up_z(t.qpos[:, 3:7])
    assert np.all(ups < t.up), "each state is past the threshold it was kept at"
    cfg = TrainConfig(env="antmaze", task="right", right_starts=str(tips), obs_frame="heading", max_goal_end=1.0,
                      min_goal=0.2, max_goal_start=1.0, episode_steps=50)
    train, held = RightingArena(cfg), RightingArena(cfg, held_out=True)
    assert set(train.starts).isdisjoint(held.starts) and all(k % 10 == 0 for k in held.starts)
    obs, _ = train.reset(seed=1)
    assert train.env.up_z(train.raw) < 0.55  # one step from a tipping state


def test_the_righting_reward_counts_only_the_net_rise(tips):
    """Rocking earns nothing: the shaped part of the return is twice the net rise of up-z."""
    from ink.config import TrainConfig
    from ink.lowlevel.arenas import RightingArena

    cfg = TrainConfig(env="antmaze", task="right", right_starts=str(tips), obs_frame="heading", max_goal_end=1.0,
                      min_goal=0.2, max_goal_start=1.0, episode_steps=60)
    arena = RightingArena(cfg)
    arena.reset(seed=3)
    start, total, rng = arena.env.up_z(arena.raw), 0.0, np.random.default_rng(0)
    for _ in range(60):
        _, reward, term, trunc, info = arena.step(rng.uniform(-1, 1, 8))
        total += reward - (1.0 if info["is_success"] else 0.0) + (1.0 if arena.env.up_z(arena.raw) < -0.9 else 0.0)
        if term or trunc:
            break
    assert total == pytest.approx(2.0 * (arena.env.up_z(arena.raw) - start), abs=1e-9)


def test_a_checkpoint_not_trained_to_right_is_refused_in_one_line():
    from ink.build import build
    from ink.compose import compose
    from ink.config import ConfigError

    with pytest.raises(ConfigError, match="lowlevel.righting: .*antmaze.pt was not trained to right the ant"):
        build(compose(["env=antmaze", "lowlevel.righting=antmaze"]))


def test_the_scripted_righting_gives_each_gait_its_steps_in_order():
    from ink.lowlevel.righting import GAITS, GaitRighting

    order = [GAITS[3], GAITS[0]]
    r = GaitRighting(order, switch_after=5, up_z=lambda obs: 1.0, below=0.5, limit=100)
    r.start(None)
    acts = [r.act(None) for _ in range(12)]
    assert np.allclose(acts[0], GAITS[3].action(0)) and np.allclose(acts[4], GAITS[3].action(4))
    assert np.allclose(acts[5], GAITS[0].action(0)) and np.allclose(acts[10], GAITS[3].action(0)), "then round again"
    assert np.allclose(GAITS[1].action(0), np.sin(-np.arange(8) * np.pi / 2)), "the other joint order"
    settling = GaitRighting(order, switch_after=5, up_z=lambda obs: 1.0, below=0.5, limit=100, settle=3)
    settling.start(None)
    acts = [settling.act(None) for _ in range(4)]
    assert not np.any(acts[:3]) and np.allclose(acts[3], GAITS[3].action(0)), "no torque while it settles, then the gaits"


def test_a_damaged_scripted_righting_is_refused_in_one_line(tmp_path):
    from ink.lowlevel.righting import recovery

    bad = tmp_path / "r.json"
    bad.write_text('{"kind": "gait_righting", "order": []}')
    with pytest.raises(ValueError, match="not a scripted righting"):
        recovery(str(bad), lambda obs: 1.0, 0.5, 400, 0)


def test_fit_orders_the_gaits_greedily_and_measures_the_held_out_states(tmp_path):
    """Standing starts (a few jostled): some gaits keep the ant up, others throw it over."""
    from ink.envs.layouts import load_layout
    from ink.envs.mujoco import AntMaze
    from ink.lowlevel.righting import GAITS, GaitRighting, fit
    from ink.lowlevel.tipping import Tips

    env = AntMaze(load_layout("gr_medium"))
    cell = env.layout.free_cells()[0]
    env.reset(seed=0, options={"start": cell, "goal": cell})
    rng = np.random.default_rng(0)
    qpos = np.repeat(env.data.qpos[None], 11, 0)
    qvel = rng.normal(0.0, 0.5, (11, len(env.data.qvel)))
    Tips(qpos, qvel, np.zeros(11, dtype=np.int64), np.full(11, 0.5), ("gr_medium",)).save(tmp_path / "t.npz")
    spec = fit(str(tmp_path / "t.npz"), tmp_path / "r.json", steps=60, switch_after=30, progress=False)
    m = spec["measured"]
    each = m["each_gait_within_switch_after"]
    assert len(each) == len(GAITS) and (m["train_states"], m["held_out_states"]) == (9, 2)  # states 0 and 10 held out
    first = GAITS.index(type(GAITS[0])(**spec["order"][0]))
    assert each[first] == max(each), "the first gait is the one that rights most states alone"
    loaded = GaitRighting.load(tmp_path / "r.json", env.up_z, 0.5, 400)
    assert [g.frequency for g in loaded.order] == [g["frequency"] for g in spec["order"]]


def test_a_hand_over_above_the_hand_back_is_refused_in_one_line():
    from ink.compose import compose
    from ink.config import ConfigError, validate

    with pytest.raises(ConfigError, match="right_below < right_until"):
        validate(compose(["env=antmaze", "lowlevel.right_below=0.9"]))


def test_the_shipped_ant_has_its_recovery_and_the_trace_names_it(tmp_path):
    from ink.build import build
    from ink.compose import compose
    from ink.lowlevel.righting import GaitRighting

    run = build(compose(["env=antmaze"]))
    assert isinstance(run.lowlevel.recovery, GaitRighting) and run.lowlevel.recovery.below == 0.8
    assert run.lowlevel.recovery.until == 0.85 and run.lowlevel.recovery.limit == 1600
    off = build(compose(["env=antmaze", "lowlevel.righting=null"]))
    assert off.lowlevel.recovery is None
    from ink.record import record
    from ink.trace import read_trace

    record(compose(["env=antmaze", "step_cap=1"]), tmp_path / "t.mcap")
    meta = read_trace(tmp_path / "t.mcap").metadata["lowlevel"]
    assert meta["righting"].endswith("antmaze_righting.json") and len(meta["righting_sha256"]) == 64


def test_a_trace_with_falls_and_rightings_reproduces_message_for_message(tmp_path):
    """A hand-over set just below walking height makes every wobble a 'fall' (on any CPU): the
    events are in the trace, with their states, and re-executing the trace gives the same stream."""
    from ink.compose import compose
    from ink.record import record
    from ink.trace import read_trace
    from ink.trace.messages import Subgoal
    from replay.reproduce import reproduce

    path = tmp_path / "wobbly.mcap"
    record(compose(["env=antmaze", "lowlevel.right_below=0.98", "lowlevel.right_until=0.985", "lowlevel.right_for=300",
                    "step_cap=4"]), path)
    subgoals = [m for m in read_trace(path).on("/subgoal") if isinstance(m, Subgoal)]
    kinds = [e.kind for m in subgoals for e in m.events]
    assert Event.FELL in kinds and Event.RIGHTED in kinds
    for m in subgoals:  # each execution ends once, last; a fall or a righting names a state of its own execution
        assert [e.kind in ENDINGS for e in m.events] == [False] * (len(m.events) - 1) + [True]
        assert all(0 <= e.at < m.samples for e in m.events[:-1])
    report = reproduce(path)
    assert report.identical, report.text()


def test_a_trained_righting_policy_is_saved_weights_only_and_taken_as_a_recovery(tips, tmp_path):
    from ink.config import TrainConfig
    from ink.envs.mujoco import AntMaze
    from ink.lowlevel.righting import Righting, recovery
    from ink.lowlevel.train import train

    cfg = TrainConfig(env="antmaze", task="right", right_starts=str(tips), algo="ppo", net=(16, 16), n_envs=2,
                      ppo_steps=64, batch_size=64, total_steps=256, eval_every=128, eval_episodes=2,
                      final_eval_episodes=2, checkpoint_every=256, obs_frame="heading", normalize=True,
                      episode_steps=30, min_goal=0.2, max_goal_start=1.0, max_goal_end=1.0)
    meta = train(cfg, tmp_path / "out", tmp_path / "right")
    assert set(meta["success_at_distance_cells"]) == {"righted"} and meta["train"]["task"] == "right"
    r = recovery(str(tmp_path / "right.pt"), AntMaze.up_z, 0.8, 100, seed=0)
    assert isinstance(r, Righting) and r.hold == cfg.right_hold
    obs = np.zeros(29)
    obs[3] = 1.0  # upright
    assert r.act(obs).shape == (8,) and not r.tipped(obs)


def test_standing_includes_its_thresholds_and_a_gait_is_its_documented_sine():
    from ink.lowlevel.righting import STAND_HEIGHT, UPRIGHT, Gait, stands

    assert stands(UPRIGHT, STAND_HEIGHT) and not stands(UPRIGHT, STAND_HEIGHT - 1e-9) and not stands(UPRIGHT - 1e-9, 1.0)
    g = Gait(0.1, 0.3, -1)
    j = np.arange(8)
    assert np.allclose(g.action(7), np.sin(2 * np.pi * 0.1 * 7 + 0.3 - j * np.pi / 2))  # at step 7: 0.7 cycles


def test_steps_to_stand_counts_the_steps_until_hold_standing_in_a_row(monkeypatch):
    """A fake body that stands from its 4th step: with hold 3, standing is counted at the 6th step."""
    import ink.lowlevel.tipping as tipping
    from ink.lowlevel.righting import steps_to_stand

    class Body:
        t = 0

        def step(self, action):
            self.t += 1
            return np.array([float(self.t >= 4)]), 0.0, False, False, {}

    class Stands:
        hold, limit = 3, 50

        def start(self, obs):
            pass

        def act(self, obs):
            return np.zeros(8)

        def standing(self, obs):
            return bool(obs[0])

    monkeypatch.setattr(tipping, "place", lambda env, qpos, qvel: np.array([0.0]))
    assert steps_to_stand(Body(), None, None, Stands()) == 6


@pytest.mark.parametrize("args,needle", [(["--out", "o.json"], "required: --tips"), (["--tips", "x.npz", "--out", "o.json", "--settle", "-1"], "--settle >= 0"),
                                         (["--tips", "x.npz", "--out", "o.json", "--switch-after", "0"], "--switch-after >= 1")])
def test_the_fit_commands_bad_arguments_are_refused(args, needle):
    import subprocess
    import sys

    res = subprocess.run([sys.executable, "-m", "ink.lowlevel.righting", "fit", *args], capture_output=True, text=True,
                         timeout=120, cwd=Path(__file__).resolve().parents[1])
    assert res.returncode == 2 and needle in res.stderr, res.stderr


def test_the_fit_command_takes_the_smallest_valid_arguments(tmp_path):
    """--switch-after 1 and --settle 0 are valid: the command goes on to read the tips (none here)."""
    import subprocess
    import sys

    res = subprocess.run([sys.executable, "-m", "ink.lowlevel.righting", "fit", "--tips", str(tmp_path / "none.npz"),
                          "--out", str(tmp_path / "o.json"), "--switch-after", "1", "--limit", "1", "--settle", "0"],
                         capture_output=True, text=True, timeout=120, cwd=Path(__file__).resolve().parents[1])
    assert "need --switch-after" not in res.stderr and "none.npz" in res.stderr, res.stderr


def test_the_shipped_order_is_made_of_the_gaits_the_fit_searches():
    """The shipped recovery (antmaze_righting.json) was fitted by ``fit`` over GAITS: each of its
    gaits is one of them, and the search covers both frequencies it uses (a mutation survivor
    changed a searched frequency, leaving the shipped order outside the search)."""
    import json
    from dataclasses import asdict

    from ink.lowlevel.policy import CHECKPOINT_DIR
    from ink.lowlevel.righting import GAITS

    spec = json.loads((CHECKPOINT_DIR / "antmaze_righting.json").read_text())
    searched = [asdict(g) for g in GAITS]
    assert spec["order"] and all(any(g["frequency"] == s["frequency"] and g["direction"] == s["direction"]
                                     and abs(g["phase"] - s["phase"]) < 1e-12 for s in searched) for g in spec["order"])
    assert {g["frequency"] for g in spec["order"]} == {0.05, 0.1} == {g.frequency for g in GAITS}
