# negative structural damping
# expect-key: bridge.damping_ratio
# expect: must be >= 0
name: bad
bridge:
  damping_ratio: -0.01
