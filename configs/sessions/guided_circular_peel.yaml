# yaml-language-server: $schema=../schemas/session.schema.json
# Circular peel of the egg's inner shell membrane, the capsulorhexis manoeuvre (seed slide 97;
# docs/study_circular_peel.md). The flap, grasped 1 mm ahead of the front along the intended
# circle (radius 2.5 mm about [-2.5, 0] mm) and 1 mm above it, is folded over the attached
# membrane (a peel angle near 135 degrees) and the operator draws the tip along a half circle
# of that radius (trace_path) at 0.4 mm/s (clinical peeling: 0.1-0.5 mm/s). The front steers
# (docs/tissue.md, "The steering front"): it turns toward the flap's in-plane pull, so the torn
# edge follows the tip, within a curvature of 2 / w. Local force minimization
# (scaling.local_minimization, slides 93 and 97) magnifies the tip force lateral to the
# operator's intended motion; the study circular_peel runs it at sensitivity 0, 0.5 and 1 and
# measures how far the peeled edge departs from a circle. SI units. Isotropic G_c w, a
# lognormal field of mean 4 mN and CV 0.2; the 7 mN tip-force limit holds (tensile strength 9 mN).
session:
  name: guided_circular_peel
  mode: cooperative
  duration: 30.0
  seed: 1
sim:
  robot: {kind: steady_hand}
  tip_sensor: {transverse: {noise: 0.00025, range: 0.02}, axial: {noise: 0.002, range: 0.02}}  # the FBG tool's defaults
  handle_sensor: {noise: 0.005}
  tissue:
    kind: membrane
    front: [-0.0001973, -0.0009735, 0.139]    # 1 mm (of arc) behind the tip on the circle, 1 mm below it
    path: {steer: [0.389418, 0.921061, 0]}   # the circle's tangent there; the front steers from it
    adhesion_hard: 0.004           # G_c w (N): isotropic
    adhesion_soft: 0.004
    tensile_strength: 0.009
    substrate: {stiffness: 754.247, exponent: 1.5, damping: 2.0, normal: [0, 0, 1]}   # what lies under it (docs/tissue.md)
    adhesion_field: {cv: 0.2, correlation_length: 0.001, seed: 3, extent: 0.02}
scaling:
  mode: cooperative
  admittance: {alpha: 0.002, gamma: 250.0}
  limit: {f_max: 0.007, f_spring: 0.0015, spring_speed: 0.005}
  local_minimization: {gamma_lateral: 5000.0, sensitivity: 0.5}
controller:
  objectives: {tip_tracking: {position_weight: 1.0, orientation_weight: 0.1}, joint_motion: {weight: 0.01}}
operator:
  hand: {stiffness: 200.0, damping: 5.0, tremor_amplitude: 2.0e-5, reaction_delay: 0.05}
  script:
    - {hold: 0.5}
    - trace_path:                  # the intended circle (radius 2.5 mm about [-2.5, 0] mm), a half turn counter-clockwise
        [[0.0, 0.0, 0.14],
        [-3.8e-05, 0.0004341, 0.14],
        [-0.0001508, 0.0008551, 0.14],
        [-0.0003349, 0.00125, 0.14],
        [-0.0005849, 0.001607, 0.14],
        [-0.000893, 0.0019151, 0.14],
        [-0.00125, 0.0021651, 0.14],
        [-0.0016449, 0.0023492, 0.14],
        [-0.0020659, 0.002462, 0.14],
        [-0.0025, 0.0025, 0.14],
        [-0.0029341, 0.002462, 0.14],
        [-0.0033551, 0.0023492, 0.14],
        [-0.00375, 0.0021651, 0.14],
        [-0.004107, 0.0019151, 0.14],
        [-0.0044151, 0.001607, 0.14],
        [-0.0046651, 0.00125, 0.14],
        [-0.0048492, 0.0008551, 0.14],
        [-0.004962, 0.0004341, 0.14],
        [-0.005, 0.0, 0.14]]
      speed: 0.0004
    - {hold: 1.0}
