# misspelt 'bridge'
# expect-key: brige
# expect: unknown key
name: bad
brige:
  depth: 0.45
