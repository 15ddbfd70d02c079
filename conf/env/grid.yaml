# The symbolic grid: a known true world with bump sensing, the agent starting with an unknown map.
name: grid
world: h:3:5        # h:ROW:OPENING, v:COLUMN:OPENING or empty (ignored when map_file is set)
map_file: null      # ASCII map, top row first: '#' wall, '.' free
shape: [10, 10]     # rows, columns (for world specs)
start: [0, 0]       # x (column), y (row)
goal: [9, 9]
# executor settings read by the continuous low levels (unused by the grid's one-step moves)
subgoal_budget: 1
carrot: null
stochastic: false
recenter: null
unstick_steps: 0
stall_steps: 1
scripted_gain: 1.0
scripted_damping: 0.0
