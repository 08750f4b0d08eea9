# a negative run-up
# expect-key: road.approach
# expect: must be >= 0
name: bad
road:
  approach: -10.0
