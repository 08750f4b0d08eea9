# centreline 0.5 m from the edge, wheels at -0.5 and 1.5 m
# expect-key: grid.paths.4
# expect: off the deck
name: bad
grid:
  paths:
    "4": 4.0
