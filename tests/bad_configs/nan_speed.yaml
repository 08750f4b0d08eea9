# not a number (.nan)
# expect-key: grid.speeds[0]
# expect: finite number
name: bad
grid:
  speeds: [.nan]
