# BWTS. python -m ink.run planner=bwts [planner.belief=hv]
name: bwts
belief: null            # null: InK-BWTS, belief sets generated from the map (Alg. 2); or a prior: h, v, hv
iterations: 2000        # search budget per tree (the paper: 200000; stops early once the tree is complete)
rebuild_iterations: 500   # budget each time the policy leaves the expanded tree
c_e: 1.5                # LCB exploration constant
seed: ${seed}
chance_rule: sample     # sample (|W+|/|W|) or deterministic (argmin N(child) |W \ child|)
