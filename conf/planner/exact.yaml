# Optimal policy over a small prior belief set (exact AND-OR search; fails clearly past node_budget).
defaults:
  - /schema/planner/exact@_here_
  - _self_
name: exact
belief: h
weights: null              # the worlds' prior weights (as planner=bwts's): the optimum C*_w under them
node_budget: 2000000       # search nodes per decision before it gives up (exit 2, the trace says why)
seconds_budget: 300        # seconds per decision before it gives up; a progress bar shows after 5 s
