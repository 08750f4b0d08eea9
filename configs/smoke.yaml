# A tiny, fast campaign for trying the tools and for the tests: one path, one speed, two roads,
# a coarse 1.5 m plate mesh and a short approach.
#
#   campaign launch configs/smoke.yaml        # store: data/smoke/
name: smoke

bridge:
  type: plate
  n_x: 6
  n_y: 6

road:
  approach: 20.0           # m

grid:
  paths:
    "2": 0.0
  speeds: [20.0]

seeds: 2
root_seed: 12345
