# Poisson's ratio of 0.5 or more
# expect-key: bridge.nu
# expect: must be < 0.5
name: bad
bridge:
  nu: 0.5
