# a massless axle
# expect-key: vehicle.axle_mass_front
# expect: must be > 0
name: bad
vehicle:
  axle_mass_front: 0.0
