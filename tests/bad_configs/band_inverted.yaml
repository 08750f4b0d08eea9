# an empty frequency band
# expect-key: road.n_max
# expect: must be > road.n_min
name: bad
road:
  n_min: 3.0
  n_max: 2.0
