# yaml-language-server: $schema=../schemas/session.schema.json
# Suturing without the fixtures (the study's manual arm, docs/study_suturing.md): the same arm,
# needle and pad in cooperative mode with no task sequence. Freehand mode would be the seed's
# manual arm, but it refuses tissues (the free tool's contact has no stability check:
# docs/freehand.md). The cooperative handle force only translates the tool, so the hand carries
# the needle point along the ideal circle by translation (exact hands would enter at the entry
# and leave at the exit); its tremor, drift and visual delay (operator.subject) make the error.
session:
  name: suturing_manual
  mode: cooperative
  duration: 8.0
  seed: 5
sim:
  robot: {kind: arm, q: [0, 0.6, 0, -1.4, 0, 1.14159, 0]}   # A6 = pi - 2: the tool axis vertical (home tilts it 2.4 deg)
  tip_sensor: {noise: 0.00025, range: 0.1}
  tissue:
    kind: needle_pad
    point: [0.600869, 0.005657, 0.288525]       # 2 mm below the needle point at start
    normal: [0, 0, 1]
    entry: [0.600869, 0.005657, 0.288525]       # under the point: the approach is along the normal
    exit: [0.602939, -0.002071, 0.288525]    # 8 mm from the entry, 15 degrees off the needle's plane
    needle: {radius: 0.008, arc_deg: 135.0, axis: [1, 0, 0]}   # the bite turns the wrist across the arm (docs/study_suturing.md)
scaling:
  mode: cooperative
  admittance: {alpha: 0.004, gamma: 5.0}
  limit: {f_max: 0.08, f_spring: 0.02}
controller:
  objectives: {tip_tracking: {position_weight: 1.0, orientation_weight: 0.1}, joint_motion: {weight: 0.01}}
operator:
  hand: {stiffness: 600.0, damping: 5.0, max_velocity: 0.01}
  script:
    - {hold: 0.2}
    - {move_to: [0.600869, 0.000000, 0.302182], speed: 0.004}   # the point onto the entry, as the hand aims
    - {hold: 0.5}
    - follow:                                        # the point along the ideal circle, by translation
        - [0.601148, -0.001041, 0.301663]
        - [0.601443, -0.002145, 0.301311]
        - [0.601750, -0.003287, 0.301133]
        - [0.602059, -0.004443, 0.301133]
        - [0.602365, -0.005585, 0.301311]
        - [0.602661, -0.006689, 0.301664]
        - [0.602940, -0.007730, 0.302184]
        - [0.603196, -0.008684, 0.302858]
      speed: 0.002
    - {hold: 1.0}
