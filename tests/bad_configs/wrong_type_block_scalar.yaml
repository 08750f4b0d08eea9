# a scalar where the road block is expected
# expect-key: road
# expect: must be a mapping of keys
name: bad
road: A
