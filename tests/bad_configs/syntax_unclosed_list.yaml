# a flow list never closed
# expect-key: syntax_unclosed_list.yaml
# expect: invalid YAML at line
name: bad
grid:
  speeds: [15.0, 20.0
