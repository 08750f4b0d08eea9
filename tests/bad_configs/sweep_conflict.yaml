# which value would win?
# expect-key: grid.damping_ratio
# expect: remove bridge.damping_ratio
name: bad
bridge:
  damping_ratio: 0.03
grid:
  damping_ratio: [0.02, 0.04]
