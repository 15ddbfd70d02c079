# Optimal policy over a small prior belief set (exact AND-OR search; fails clearly past node_budget).
name: exact
belief: h
node_budget: 2000000
