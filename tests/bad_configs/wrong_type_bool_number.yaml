# YAML reads 'yes' as a boolean
# expect-key: vehicle.half_track
# expect: valid number
name: bad
vehicle:
  half_track: yes
