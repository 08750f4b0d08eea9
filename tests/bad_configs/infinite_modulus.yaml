# an infinitely stiff slab (.inf)
# expect-key: bridge.e_x
# expect: finite number
name: bad
bridge:
  e_x: .inf
