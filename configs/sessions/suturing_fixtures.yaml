# yaml-language-server: $schema=../schemas/session.schema.json
# Suturing with virtual fixtures (seed slides 63-68, docs/study_suturing.md): the 7-DOF arm holds
# an 8 mm, 3/8-circle needle at its tip; the operator pushes the handle (cooperative mode) and a
# task sequence of fixtures turns the push into the motion each phase allows: approach along the
# entry's normal, yaw and pitch about the entry until the needle plane holds the entry, the exit
# and the normal, puncture and bite by rotation about the needle's axis (the point on the ideal
# circle), ended by the operator's button. The pad resists the needle point (Hunt-Crossley).
session:
  name: suturing_fixtures
  mode: cooperative
  duration: 11.0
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
    # four marks on the pad, the corners of a 30 mm square about the middle of entry and exit
    fiducials: [[0.586904, -0.013207, 0.288525], [0.616904, -0.013207, 0.288525], [0.616904, 0.016793, 0.288525], [0.586904, 0.016793, 0.288525]]
  # The fixtures know the marked points through the pad's registration (docs/registration.md's
  # 0.3 mm per axis, as the skull's sessions; docs/study_suturing.md); the metrics use the true ones.
  registration: {fiducial_error: 0.0003, seed: 7}   # the seed of path_tracing.yaml's registration
scaling:
  mode: cooperative
  admittance: {alpha: 0.004, gamma: 5.0}   # the pad force x 5 against the hand
  limit: {f_max: 0.08, f_spring: 0.02}
controller:
  # A light hold on the orientation: the fixtures turn the push into rotation about a 5-16 mm lever.
  objectives: {tip_tracking: {position_weight: 1.0, orientation_weight: 0.01}, joint_motion: {weight: 0.01}}
# The button: at the last hold (segment 16; a follow counts a segment per point).
task: {kind: suture, button_segment: 16, puncture_force: 0.005, band: 1.0e-4, reach: 5.0e-5}
operator:
  hand: {stiffness: 600.0, damping: 5.0, max_velocity: 0.01}
  script:
    - {hold: 0.2}
    - {move_by: [0.0, 0.0, -0.003], speed: 0.005}           # approach: the point down to the entry, pressed on
    - {hold: 0.3}
    - {move_by: [0.002635, 0.000347, 0.000000], speed: 0.005}        # yaw about the normal: 15 degrees
    - {hold: 0.3}
    - {move_by: [-0.001447, 0.005401, 0.001498], speed: 0.005}      # pitch about the needle axis
    - {hold: 0.3}
    - follow:                                               # the tip's ideal arc about the centre, led past the exit
        - [0.600925, 0.005448, 0.302502]
        - [0.600533, 0.006909, 0.301449]
        - [0.600214, 0.008099, 0.300078]
        - [0.599985, 0.008954, 0.298461]
        - [0.599858, 0.009429, 0.296685]
        - [0.599839, 0.009498, 0.294843]
        - [0.599930, 0.009159, 0.293034]
        - [0.600126, 0.008428, 0.291353]
      speed: 0.004
    - {hold: 2.0}                                           # pushing on while the needle comes out
    - {hold: 0.5}                                           # the button: the bite is done
