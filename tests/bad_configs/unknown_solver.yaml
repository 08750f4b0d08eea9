# a solver that does not exist
# expect-key: solver.method
# expect: must be one of
name: bad
solver:
  method: magic
