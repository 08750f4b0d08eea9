# 0.5 m samples cannot hold 2.83 cycle/m
# expect-key: road.dx
# expect: samples the profile too coarsely
name: bad
road:
  dx: 0.5
