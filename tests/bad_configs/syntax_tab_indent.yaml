# YAML forbids tabs for indentation
# expect-key: syntax_tab_indent.yaml
# expect: invalid YAML at line
name: bad
bridge:
	depth: 0.45
