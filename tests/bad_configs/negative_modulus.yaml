# a negative Young's modulus
# expect-key: bridge.e_x
# expect: must be > 0
name: bad
bridge:
  e_x: -35.0e9
