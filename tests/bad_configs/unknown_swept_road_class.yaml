# an unknown class in a sweep
# expect-key: grid.road_class[1]
# expect: must be one of
name: bad
grid:
  road_class: [A, Q]
