# 0.05 s is 1.7 steps per axle-hop period (11.6 Hz)
# expect-key: solver.dt
# expect: does not resolve the truck's axle hop
name: bad
solver:
  dt: 0.05
