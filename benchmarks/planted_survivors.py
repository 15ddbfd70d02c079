"""Plant each survivor of issue #31 in turn (the bugs the suite once let pass), run the test meant to catch it, restore the file: `python benchmarks/planted_survivors.py [S1 S2 ...]`. Prints CAUGHT or SURVIVED per bug."""
import subprocess, sys
from pathlib import Path
ROOT = Path(__file__).resolve().parent.parent
T = "tests/test_survivors.py::"
BUGS = [
 ("S1 positions ignored as wall-clock", "replay/reproduce.py", 'WALL_CLOCK = ("seconds",)', 'WALL_CLOCK = ("seconds", "positions")',
  T + "test_reproduce_finds_a_tampered_value_in_every_field_and_names_it"),
 ("S2 90% interval printed as 95%", "ink/bench/paired.py", "return float(np.percentile(means, 2.5)), float(np.percentile(means, 97.5))",
  "return float(np.percentile(means, 5)), float(np.percentile(means, 95))", T + "test_a_95_percent_bootstrap_interval_covers_the_true_mean_about_95_percent_of_the_time"),
 ("S3 relative as mean of ratios", "ink/bench/paired.py", '"relative": float(cand.sum() / total - 1.0) if total else None',
  '"relative": float(np.mean(cand / base) - 1.0) if total else None', T + "test_the_relative_change_is_the_ratio_of_totals_on_uneven_pairs"),
 ("S4 env.goal not a replicate", "replay/report.py", 'REPLICATE_OPTIONS = ("seed", "env.start", "env.goal")', 'REPLICATE_OPTIONS = ("seed", "env.start")',
  T + "test_a_start_goal_pair_is_pooled_as_a_replicate_as_a_seed_is"),
 ("S5 unfinished goals in open loop", "replay/compare.py", "        if not ep.finished:\n            continue\n", "",
  T + "test_open_loop_rows_and_finished_goals_leave_out_cut_and_interrupted_goals"),
 ("S6 interrupted counted as finished", "replay/rebuild.py", "return self.end is not None and self.end.outcome != Outcome.INTERRUPTED",
  "return self.end is not None", T + "test_open_loop_rows_and_finished_goals_leave_out_cut_and_interrupted_goals"),
 ("S7 flusher flushes once", "ink/trace/mcap_io.py", "                if self._waiting:\n                    self._flush_locked()\n",
  "                if self._waiting:\n                    self._flush_locked()\n                    return\n", T + "test_the_flusher_keeps_flushing_period_after_period"),
 ("S8 first out of sight minus one", "ink/core/sight.py", "    for i in range(len(path) - 1, 1, -1):\n        c = path[i]\n        if np.hypot(c[0] - start[0], c[1] - start[1]) <= reach + 1e-9 and in_sight(cells, start, c, clearance):\n            return i\n    return 1\n",
  "    for i in range(2, len(path)):\n        c = path[i]\n        if not (np.hypot(c[0] - start[0], c[1] - start[1]) <= reach + 1e-9 and in_sight(cells, start, c, clearance)):\n            return i - 1\n    return len(path) - 1\n",
  T + "test_farthest_in_sight_is_the_farthest_path_cell_in_sight_on_random_maps"),
 ("S9 stale fallback", "ink/planners/subgoals.py", "        missed = self._straight is not None and cell != self._straight\n        self._straight = None\n",
  "        missed = self._straight is not None and cell != self._straight\n", T + "test_a_straight_move_that_arrived_leaves_no_fallback_behind"),
 ("S10 ant reset", "ink/lowlevel/ant.py", "    def start(self, obs: np.ndarray, target: np.ndarray) -> None:\n        self.best, self.since, self.shaking = np.inf, 0, 0\n",
  "    def start(self, obs: np.ndarray, target: np.ndarray) -> None:\n", T + "test_the_ants_unsticking_starts_afresh_with_each_subgoal"),
 ("S11 fallen cell not learned", "ink/lowlevel/continuous.py", "            cell = ab.cell_of(pos)\n            if not passed or passed[-1] != cell:\n                passed.append(cell)\n",
  "            cell = ab.cell_of(pos)\n            if env.failed(obs):\n                event = MonitorEvent(Event.FAILED, subgoal)\n                break\n            if not passed or passed[-1] != cell:\n                passed.append(cell)\n",
  T + "test_the_cell_the_body_fell_in_is_learned_before_the_failure"),
]
only = sys.argv[1:]
for name, f, old, new, test in BUGS:
    if only and name.split()[0] not in only:
        continue
    p = ROOT / f
    src = p.read_text()
    assert src.count(old) == 1, (name, src.count(old))
    p.write_text(src.replace(old, new))
    try:
        r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", test], cwd=ROOT,
                           capture_output=True, text=True, timeout=600)
    finally:
        p.write_text(src)
    print(f"{name:38} {'CAUGHT' if r.returncode else 'SURVIVED'} by {test.split('::')[1][:70]}", flush=True)
