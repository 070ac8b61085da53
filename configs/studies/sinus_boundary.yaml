# The anatomy boundary inside the sinus cavity (seed slides 49-58; docs/study_sinus_boundary.md):
# the boundary constraints on and off, the hand pushing the tool toward the walls with 0.5, 1, 2
# or 4 N along one of six directions (+-x, +-y, +-z of the world frame, which is the cavity's:
# x its 30 mm length, y its 21 mm width, z its 42 mm height; -z is the floor 2 mm under the tip,
# +z the roof 30-odd mm above it, where the shaft leaves through the port), 2 seeds per cell
# (the sensors' noise, the hand's tremor and drift). The controller knows the cavity through a
# registration with error (the base session's sim.registration: 0.3 mm SD fiducials, TRE 0.17
# mm RMS and 0.22 mm at most over the walls); anatomy/clearance measures the tool against the
# true cavity; the walls are not in the physics (the base session says why). Each trial: 0.2 s
# of hold, then 1.0 s of push.
# The seed (slides 57-58): "typically 20 to 39 constraints", "6 ms/iteration on 2GHz Pentium 4
# PC", "the average time in each control loop for the boundary searching is ~6ms": a range and
# an "about", no mean and SD: `seed_figures` puts them in the report beside ours (and
# docs/study_sinus_boundary.md beside our table).
study:
  name: sinus_boundary
  base: ../sessions/sinus_boundary_push.yaml
  seeds: [1, 2]
factors:
  boundary:
    "on": {}
    "off": {unset: [controller.constraints]}
  force:
    "0.5": {set: {operator.script.1.force: 0.5}}
    "1": {set: {operator.script.1.force: 1.0}}
    "2": {set: {operator.script.1.force: 2.0}}
    "4": {set: {operator.script.1.force: 4.0}}
  direction:
    "x+": {set: {operator.script.1.push: [1, 0, 0]}}
    "x-": {set: {operator.script.1.push: [-1, 0, 0]}}
    "y+": {set: {operator.script.1.push: [0, 1, 0]}}
    "y-": {set: {operator.script.1.push: [0, -1, 0]}}
    "z+": {set: {operator.script.1.push: [0, 0, 1]}}
    "z-": {set: {operator.script.1.push: [0, 0, -1]}}
metrics:
  - true_clearance_min_m
  - penetration_depth_m
  - penetration_time_s
  - boundary_rows_mean
  - boundary_rows_max
  - active_rows_mean
  - active_rows_max
  - boundary_time_mean_s
  - boundary_time_max_s
  - controller_failures
  - safety_events
seed_figures:
  slide: 57
  source: "M. Li et al., seed slides 57-58 (the sinus, 2 GHz Pentium 4)"
  figures:
    - {what: "constraints per cycle", seed: "typically 20 to 39", ours: [boundary_rows_mean, boundary_rows_max, active_rows_max]}
    - {what: "boundary search time per cycle", seed: "~6 ms (6 ms an iteration)", ours: [boundary_time_mean_s, boundary_time_max_s]}
plots:
  - {kind: line, metric: penetration_depth_m, x: force, hue: boundary, facet: direction}
  - {kind: line, metric: true_clearance_min_m, x: force, hue: boundary, facet: direction}
