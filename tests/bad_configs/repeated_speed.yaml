# the same jobs twice
# expect-key: grid.speeds
# expect: repeated
name: bad
grid:
  speeds: [15.0, 15]
