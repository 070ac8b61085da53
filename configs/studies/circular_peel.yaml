# The egg-membrane capsulorhexis (seed slide 97; docs/study_circular_peel.md): the
# guided_circular_peel session, the operator drawing the grasped flap along a half circle of 2.5 mm
# radius, with the tip forces lateral to the intended motion magnified (local force
# minimization) at sensitivity 0 (plain uForce scaling), 0.5 and 1 (slides 93, 97). The front
# steers toward the flap's pull (docs/tissue.md, "The steering front"); the metric is how far
# the peeled edge departs from a circle: the radius SD about the intended centre (reported) and
# about the edge's own least-squares circle, and the mean radius error. The `outline` plot draws
# the peeled edge of each level's first trial. The seed gives no figures ("results in a peel
# pattern seen in capsulorhexis"): no seed table. 6 seeds per level.
study:
  name: circular_peel
  base: ../sessions/guided_circular_peel.yaml
  trials: 6
factors:
  sensitivity:
    "0": {set: {scaling.local_minimization.sensitivity: 0.0}}
    "0.5": {set: {scaling.local_minimization.sensitivity: 0.5}}
    "1": {set: {scaling.local_minimization.sensitivity: 1.0}}
metrics:
  - outline_radius_sd_m
  - outline_radius_sd_fit_m
  - outline_radius_error_m
  - peeled_length_m
  - peak_tissue_force_n
  - tears
  - safety_events
  - steer_limited
plots:
  - {kind: outline, metric: outline_radius_sd_m, x: sensitivity}
  - {kind: line, metric: outline_radius_sd_m, x: sensitivity}
