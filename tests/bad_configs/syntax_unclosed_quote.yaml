# a quoted string never closed
# expect-key: syntax_unclosed_quote.yaml
# expect: invalid YAML
name: "bad
seeds: 2
