# YAML reads 2024-06-01 as a date
# expect-key: root_seed
# expect: valid integer
name: bad
root_seed: 2024-06-01
