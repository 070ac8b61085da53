# yaml-language-server: $schema=../schemas/session.schema.json
# Guided strip peel (seed slide 96; docs/study_strip_peel.md): the cooperative peel of a strip
# whose adhesion is anisotropic, its soft (least-resistance) direction 30 degrees off the
# centreline (+x), pulled along the centreline at about 45 degrees from the bare substrate. The
# front steers (docs/tissue.md, "The steering front"): it runs where its driving force
# G w - G_c w is largest, toward the soft direction; local force minimization
# (scaling.local_minimization, slides 93 and 96) magnifies the flap's pull across the
# operator's intended motion, so the tool gives way toward where the front went. The study
# strip_peel runs it at sensitivity 0, 0.5 and 1. SI units. G_c w 1 mN along the soft axis,
# 4 mN across it; the 7 mN tip-force limit holds (tensile strength 9 mN).
session:
  name: guided_strip_peel
  mode: cooperative
  duration: 17.0
  seed: 1
sim:
  robot: {kind: steady_hand}
  tip_sensor: {transverse: {noise: 0.00025, range: 0.02}, axial: {noise: 0.002, range: 0.02}}  # the FBG tool's defaults
  handle_sensor: {noise: 0.005}
  tissue:
    kind: membrane
    front: [0.001, 0.0, 0.139]     # 1 mm ahead of and 1 mm below the grasp: a 45 degree peel
    path: {steer: [1, 0, 0]}       # starts along the centreline (+x) and steers
    adhesion_hard: 0.004           # G_c w (N) across the soft axis
    adhesion_soft: 0.001           # G_c w (N) along it
    soft_direction: [0.866025, 0.5, 0.0]   # 30 degrees off the centreline, toward +y
    tensile_strength: 0.009
    substrate: {stiffness: 754.247, exponent: 1.5, damping: 2.0, normal: [0, 0, 1]}   # the retina under it (docs/tissue.md)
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
    - {peel: [-1, 0, 1], distance: 0.004, speed: 0.0003}   # back over the bare centreline at 45 degrees
    - {hold: 1.0}
