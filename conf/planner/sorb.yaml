# SoRB (Search on the Replay Buffer), the non-InK state-graph baseline: point envs, a SAC low level
# that ships its critic. Explore, build a graph of buffer states with critic distances, follow it.
defaults:
  - /schema/planner/sorb@_here_
  - _self_
name: sorb
explore_samples: 5000   # env steps of exploration that fill the replay buffer (phase 1, counted)
explore_reach: 1.5      # exploration targets at most this many cells away, drawn uniformly in a disc
nodes: 600              # buffer states in the graph
max_distance: 2.4       # SoRB's MaxDist: edges of at most this many critic steps (1 cell: 2.4 steps, below a wall's thickness)
prune_failed: false     # true: drop a graph edge the low level failed to follow (SGM's cleanup); SoRB itself keeps its graph
