# a truck that never arrives
# expect-key: grid.speeds[0]
# expect: must be > 0
name: bad
grid:
  speeds: [0.0]
