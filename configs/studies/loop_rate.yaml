# The effect of a slower control loop (seed slide 81). The constrained controller at 1000, 500,
# 200, 100 and 50 Hz (its setpoint interpolated over the physics steps of each period) on two
# tasks: the guided wire of skull_path_tracing (how far the tip strays from the wire) and the
# boundary push of sinus_forbidden_region (how far the shaft passes the cavity's wall, which the
# controller keeps 0.5 mm away). 5 seeds per cell.
study:
  name: loop_rate
  base: ../sessions/skull_path_tracing.yaml
  trials: 5
factors:
  task:
    wire: {}
    boundary: {base: ../sessions/sinus_forbidden_region.yaml}
  period_ms:                      # the controller's period: 1000 / rate (Hz)
    "1": {set: {session.controller_rate_hz: 1000}}
    "2": {set: {session.controller_rate_hz: 500}}
    "5": {set: {session.controller_rate_hz: 200}}
    "10": {set: {session.controller_rate_hz: 100}}
    "20": {set: {session.controller_rate_hz: 50}}
metrics:
  - path_error_mean_m
  - path_error_max_m
  - min_clearance_m
  - overshoot_m
  - controller_failures
  - safety_events
plots:
  - {kind: line, metric: path_error_max_m, x: period_ms, hue: task}
  - {kind: line, metric: overshoot_m, x: period_ms, hue: task}
