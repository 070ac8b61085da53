# Guided strip peel (seed slide 96; docs/study_strip_peel.md): the guided_strip_peel session, its soft
# (least-resistance) direction 30 degrees off the centreline, pulled back along the centreline
# at about 45 degrees, with local force minimization at sensitivity 0 (plain uForce scaling),
# 0.5 and 1 (slides 93, 96). The front steers toward where its driving force is largest
# (docs/tissue.md, "The steering front"); the metrics say how far the tip and the front went
# off the centreline toward the soft side, the peak tip force and the time to peel 3 mm. The seed
# gives no figures ("the user was guided away from the centerline in the direction of lowest
# resistance"): no seed table. 8 seeds per level (the sensors' noise, the hand's tremor and
# drift; the adhesion field has its own seed in the session).
study:
  name: strip_peel
  base: ../sessions/guided_strip_peel.yaml
  trials: 8
factors:
  sensitivity:
    "0": {set: {scaling.local_minimization.sensitivity: 0.0}}
    "0.5": {set: {scaling.local_minimization.sensitivity: 0.5}}
    "1": {set: {scaling.local_minimization.sensitivity: 1.0}}
metrics:
  - tip_lateral_deviation_m
  - front_lateral_deviation_m
  - peak_tissue_force_n
  - time_to_peel_s
  - peeled_length_m
  - tears
  - safety_events
  - steer_limited
plots:
  - {kind: line, metric: tip_lateral_deviation_m, x: sensitivity}
  - {kind: line, metric: front_lateral_deviation_m, x: sensitivity}
  - {kind: line, metric: peak_tissue_force_n, x: sensitivity}
