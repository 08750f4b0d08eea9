# planes 0, 7, ..., 175 do not tile 180 degrees
# expect-key: solver.theta_step_deg
# expect: must divide 180
name: bad
solver:
  theta_step_deg: 7
