# gymnasium-robotics AntMaze (v5) built from an InK layout (4 m cells).
name: antmaze
layout: u
resolution: 1
start: null
goal: null
