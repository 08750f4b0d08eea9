# a word where a speed is expected
# expect-key: grid.speeds[1]
# expect: valid number
name: bad
grid:
  speeds: [15.0, fast]
