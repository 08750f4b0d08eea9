# a planned-job list of billions
# expect-key: seeds
# expect: must be <= 100000
name: bad
seeds: 1000000000
