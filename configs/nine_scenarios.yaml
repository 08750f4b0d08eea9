# The study's nine scenarios: vehicle paths '1', '2', '3' x speeds 15, 20, 25 m/s, plus the static
# case of each path, over `seeds` random class-A roads per scenario.
#
#   campaign launch configs/nine_scenarios.yaml            # store: data/nine_scenarios/
#   campaign launch configs/nine_scenarios.yaml --seeds 2  # quick run into the same store
#
# Every block takes the fields of the dataclasses in campaign/physics/params.py (SI units); a
# field left out takes the study's value. Values below are the study's, written out for reference.
name: nine_scenarios

bridge:                    # study Table 1: 9 m x 9 m orthotropic slab, simply supported
  type: plate
  length: 9.0              # m (span, x)
  width: 9.0               # m (y)
  depth: 0.45              # m
  e_x: 35.0e9              # Pa
  e_y: 32.2e9              # Pa
  shear_modulus: 14.0e9    # Pa
  nu: 0.2                  # not given by the study (see params.py)
  density: 2500.0          # kg/m^3
  damping_ratio: 0.03      # Rayleigh, first two modes
  n_x: 18                  # 0.5 m mesh
  n_y: 18

vehicle:
  type: truck              # the study's 5-axle articulated truck (Tables 2-5), all defaults

road:
  road_class: A            # ISO 8608 'very good'
  gd0_class_a: 16.0e-6     # m^3, study
  patch_length: 0.24       # m, tyre-patch moving average
  approach: 100.0          # m of road before the bridge

solver:
  method: modal            # or 'uncoupled' (the study's iteration; slower)
  dt: 0.002                # s, study
  contact_loss: record     # or 'error' to fail a job whose tyre force turns negative

grid:
  paths:                   # offset of the vehicle centreline from the bridge centreline (m)
    "1": 1.5
    "2": 0.0
    "3": 3.0
  speeds: [15.0, 20.0, 25.0]   # m/s

seeds: 100                 # random roads per scenario
root_seed: 20240601
static: true               # static envelope of each path, computed once per path
