# no random roads
# expect-key: seeds
# expect: must be >= 1
name: bad
seeds: 0
