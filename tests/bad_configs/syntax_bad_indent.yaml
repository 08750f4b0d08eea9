# a key indented less than its siblings
# expect-key: syntax_bad_indent.yaml
# expect: invalid YAML at line
name: bad
bridge:
  depth: 0.45
 width: 9.0
