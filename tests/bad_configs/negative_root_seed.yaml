# numpy seeds are non-negative
# expect-key: root_seed
# expect: must be >= 0
name: bad
root_seed: -1
