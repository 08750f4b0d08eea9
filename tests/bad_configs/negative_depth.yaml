# a slab of negative thickness
# expect-key: bridge.depth
# expect: must be > 0
name: bad
bridge:
  depth: -0.45
