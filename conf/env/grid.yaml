# The symbolic grid: a known true world with bump sensing, the agent starting with an unknown map.
defaults:
  - /schema/env/grid@_here_
  - _self_
name: grid
world: h:3:5        # h:ROW:OPENING, v:COLUMN:OPENING or empty (ignored when map_file is set)
map_file: null      # a layout file (the mazes' format): '#'/'1' wall, '.'/'0' free, top row first, '# ' comments
shape: [10, 10]     # rows, columns (for world specs)
start: [0, 0]       # x (column), y (row)
goal: [9, 9]
