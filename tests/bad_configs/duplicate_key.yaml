# PyYAML would silently keep the last value
# expect-key: seeds
# expect: key given twice
name: bad
seeds: 2
root_seed: 1
seeds: 3
