# a number given as text
# expect-key: bridge.depth
# expect: valid number
name: bad
bridge:
  depth: "0.45"
