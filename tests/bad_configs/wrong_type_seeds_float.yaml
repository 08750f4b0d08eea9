# a fractional number of seeds
# expect-key: seeds
# expect: valid integer
name: bad
seeds: 2.5
