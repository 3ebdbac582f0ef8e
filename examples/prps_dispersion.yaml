# Dispersion study of the 12-DoF PRPS model file (deployment at 1500 m to separation and touchdown).
#   kanemb sweep examples/prps_dispersion.yaml -o prps_study.h5 --workers 2
#   kanemb report prps_study.h5 -o prps_report/
# Keys are the model file's key paths; parameters.* change the named parameters before evaluation,
# so everything that depends on them (inertia, drag areas, geometry) follows.
# Solver: the model file's dopri5 at rtol = atol = 1e-6. `method: ros34pw2` (the stiff Rosenbrock
# W-method) is about 1.9x slower here: in steady descent dopri5's steps are held by the accuracy of
# the riser's stretch rate (a stiff mode the tension follows), inside its stability limit, and the
# order-3 ros34pw2 takes smaller ones
# (benchmarks/README.md, "Studies of the real system"; python benchmarks/step_control.py; a
# 1000-run variant: python benchmarks/prps_study.py).
name: prps_dispersion
doc: Landing footprint, opening load and touchdown rate of the flat circular PRPS under dispersions.
base: ../models/prps/flat_circular_drop.yaml
seed: 7
runs: 40
solver: {rtol: 1.0e-6, atol: 1.0e-6}
parameters:
  parameters.payload_mass:  {normal: {mean: 100.0, std: 8.0}}                        # kg
  parameters.drop_speed:    {uniform: {low: 50.0, high: 70.0}}                       # m/s
  parameters.riser_length:  {truncated_normal: {mean: 10.0, std: 1.0, low: 8.0, high: 12.0}}  # m
  forces.main.fill_constant: {uniform: {low: 7.0, high: 10.0}}                        # -
  parameters.wind_x:        {normal: {mean: 4.0, std: 2.0}}                          # m/s
outputs:
  peak_riser_tension: {max: forces/riser/tension}
  peak_canopy_force:  {max: "forces/main/force[norm]"}
  time_to_full_open:  {event_time: full_open}
  descent_rate_100m:  {at: bodies/payload/descent_rate, when: bodies/payload/altitude, crosses: 100, direction: down}
  max_swing:          {max_abs: "forces/main/angle_of_attack"}
  landing:            {landing: payload}
