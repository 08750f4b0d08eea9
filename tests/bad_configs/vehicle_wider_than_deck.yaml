# a 10 m wheel track on a 9 m deck
# expect-key: vehicle.half_track
# expect: wider than the deck
name: bad
vehicle:
  half_track: 5.0
