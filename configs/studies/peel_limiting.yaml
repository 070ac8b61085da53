# Force-limited membrane peeling (seed slides 91-97), with the tip-force limit on and off. The
# cooperative peel of membrane_peel, the hand pulling the tip 12 mm along a fixed direction at 45,
# 90 or 150 degrees from the bare substrate ahead of the front (the peel angle of docs/tissue.md),
# at 0.2, 0.5 or 1.0 mm/s (clinical peeling runs at 0.1-0.5 mm/s), on a membrane whose adhesion is
# uniform (CV 0) or varies along the path (CV 0.3); the strong patch 5.2 mm along the path is in
# every cell. 5 seeds per cell (the sensors' noise, the hand's tremor and drift; the adhesion
# field has its own seed in the session). Each trial lasts the pull plus 1.5 s.
study:
  name: peel_limiting
  base: ../sessions/membrane_peel.yaml
  trials: 5
factors:
  limit:
    "on": {}
    # limiting: false, not scaling.limit: null: the same session without tip-force limiting, but
    # still held to (watched against) its 7 mN limit, so that the off cells' traces keep
    # scaling/force_limit and their time above the limit and safety events are measured against
    # the same threshold as the on cells' (with the limit removed they would be NaN and none).
    "off": {limiting: false}
  angle:
    "45": {set: {operator.script.1.move_by: [-0.008485, 0.0, 0.008485]}}
    "90": {set: {operator.script.1.move_by: [0.0, 0.0, 0.012]}}
    "150": {set: {operator.script.1.move_by: [0.010392, 0.0, 0.006]}}
  speed:
    "0.2": {set: {operator.script.1.speed: 0.0002, session.duration: 61.5}}
    "0.5": {set: {operator.script.1.speed: 0.0005, session.duration: 25.5}}
    "1.0": {set: {operator.script.1.speed: 0.001, session.duration: 13.5}}
  cv:
    "0": {set: {sim.tissue.adhesion_field.cv: 0.0}}
    "0.3": {set: {sim.tissue.adhesion_field.cv: 0.3}}
metrics:
  - tears
  - peak_tissue_force_n
  - time_above_limit_s
  - peeled_length_m
  - mean_peel_rate_m_s
  - safety_events
plots:
  - {kind: rate, metric: tears, x: speed, hue: limit, facet: angle}
  - {kind: line, metric: peak_tissue_force_n, x: speed, hue: limit}
