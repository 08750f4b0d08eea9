# a damper that feeds energy in
# expect-key: vehicle.suspension_c
# expect: must be >= 0
name: bad
vehicle:
  suspension_c: -5.0e3
