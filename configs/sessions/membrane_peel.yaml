# yaml-language-server: $schema=../schemas/session.schema.json
# Cooperative membrane peel on the steady-hand robot, with uForce scaling and tip-force limiting.
# SI units. The operator pulls the grasped flap back and up; the limit keeps the tension under
# 7 mN, above the 4 mN adhesion (it peels) and below the 9 mN tensile strength (it does not tear).
session:
  name: membrane_peel
  mode: cooperative
  duration: 12.0
  seed: 1
sim:
  robot: {kind: steady_hand}
  tip_sensor: {noise: 0.00025}
  handle_sensor: {noise: 0.005}
  tissue:
    kind: membrane
    front: [0.002, 0.0, 0.139]     # 2 mm ahead of and 1 mm below the grasp (the tip at start)
    path: {line: [1, 0, 0]}        # the front peels along +x
    adhesion_hard: 0.004
    adhesion_soft: 0.004
    tensile_strength: 0.009
scaling:
  mode: cooperative
  admittance: {alpha: 0.002, gamma: 500.0}
  limit: {f_max: 0.007, f_spring: 0.0015}
controller:
  objectives: {tip_tracking: {position_weight: 1.0, orientation_weight: 0.1}, joint_motion: {weight: 0.01}}
operator:
  hand: {stiffness: 200.0, damping: 5.0, tremor_amplitude: 2.0e-5, reaction_delay: 0.05}
  script:
    - {hold: 0.5}
    - {move_by: [-0.03, 0.0, 0.01], speed: 0.003}
    - {hold: 1.0}
