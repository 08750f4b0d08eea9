# misspelt 'dt'
# expect-key: solver.step
# expect: unknown key
name: bad
solver:
  step: 0.002
