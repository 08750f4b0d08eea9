# a 12 m tyre patch on a 9 m span
# expect-key: road.patch_length
# expect: not shorter than the span
name: bad
road:
  patch_length: 12.0
