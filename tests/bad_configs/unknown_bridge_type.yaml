# neither plate nor beam
# expect-key: bridge.type
# expect: must be one of
name: bad
bridge:
  type: arch
