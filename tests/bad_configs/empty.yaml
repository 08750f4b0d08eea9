# only a comment, no keys
# expect-key: empty.yaml
# expect: is empty
