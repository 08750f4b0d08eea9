# a plate with no elements
# expect-key: bridge.n_x
# expect: must be >= 1
name: bad
bridge:
  n_x: 0
