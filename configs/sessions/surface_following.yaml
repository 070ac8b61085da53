# yaml-language-server: $schema=../schemas/session.schema.json
# Teleoperated surface following: a Touch master drives the 7-DOF arm over a compliant slab;
# a surface fixture on the master holds the hand on the slab's surface, the tip force comes
# back scaled by 100 (norm-saturated at the Touch's 3.3 N). The operator looks at the slave's
# tip through the mapping (0.15 s late) and corrects what it sees: it presses to the depth its
# script asks, 0.3 mm, and holds it against tremor and drift (docs/operator.md).
session:
  name: surface_following
  mode: teleop
  duration: 10.0
  seed: 2
sim:
  robot: {kind: arm}
  tip_sensor: {noise: 0.00025, range: 0.025}   # isotropic (both tool axes): a 0-25 mN tool, docs/sensing.md
  tissue: {kind: slab, point: [0.6107, 0.0, 0.3039], normal: [0, 0, 1]}
scaling:
  mode: teleop
  feedback: {gamma: 100.0, max_force: 3.3}
  limit: {f_max: 0.02, f_spring: 0.004}
controller:
  objectives: {tip_tracking: {position_weight: 1.0, orientation_weight: 0.1}, joint_motion: {weight: 0.01}}
master: {device: Touch}
mapping: {scale: 0.2}
fixtures: {file: ../fixtures/teleop_slab.yaml, kept_updated: [slab]}
operator:
  hand: {stiffness: 200.0, damping: 5.0, max_velocity: 0.02, max_acceleration: 0.2, max_jerk: 5.0}
  script:
    - {hold: 0.3}
    - {move_by: [0.0, 0.0, -0.004], speed: 0.005}   # 0.8 mm at the slave: 0.3 mm into the slab, 0.5 mm below
    - {move_by: [0.02, 0.0, 0.0], speed: 0.01}
    - {clutch: 0.3}
    - {move_by: [-0.02, 0.0, 0.0], speed: 0.02}
    - {move_by: [0.015, 0.01, 0.0], speed: 0.01}
    - {hold: 0.5}
