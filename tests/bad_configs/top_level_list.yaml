# a list instead of a mapping of keys
# expect-key: top_level_list.yaml
# expect: must be a mapping
- name: bad
- seeds: 2
