# every campaign needs a name
# expect-key: name
# expect: required key missing
seeds: 2
