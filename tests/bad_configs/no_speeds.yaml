# an empty grid
# expect-key: grid.speeds
# expect: at least 1 item
name: bad
grid:
  speeds: []
