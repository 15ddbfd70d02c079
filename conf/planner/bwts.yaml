# BWTS over a prior belief set (h, v or hv on the grid's shape). python -m ink.run planner=bwts
name: bwts
belief: hv              # the prior belief set W_0: h, v or hv
iterations: 200000      # root search budget (stops early once the tree is complete)
rebuild_iterations: 2000  # budget each time the policy leaves the expanded tree
c_e: 1.5                # LCB exploration constant
seed: ${seed}
chance_rule: sample     # sample (|W+|/|W|) or deterministic (argmin N(child) |W \ child|)
