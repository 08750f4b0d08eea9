# no time step
# expect-key: solver.dt
# expect: must be > 0
name: bad
solver:
  dt: 0.0
