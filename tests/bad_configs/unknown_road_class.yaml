# ISO 8608 has classes A..H
# expect-key: road.road_class
# expect: must be one of
name: bad
road:
  road_class: Z
