# yaml-language-server: $schema=../schemas/session.schema.json
# The base session of the study sinus_boundary (docs/study_sinus_boundary.md; seed slides 49-58):
# the cavity and tool of sinus_forbidden_region, the tip 2 mm over the floor, the controller
# knowing the cavity through a registration with error (six fiducials touched with 0.3 mm SD per
# axis: the summary's registration_tre_max_m is the largest error over the cavity's walls). The
# hand holds 0.2 s, then pushes the tool toward the walls with a scripted force (the study sets
# its direction and size); anatomy/clearance measures the shaft and the tip bead against the
# TRUE cavity every tick. The walls are not in the physics (collide: false): the boundary alone
# keeps the tool out, so that how far the tool goes past the wall measures the boundary, not the
# physics engine's contact stiffness (with them, the unguided tool stopped within 4 um).
session:
  name: sinus_boundary_push
  mode: cooperative
  duration: 1.2
  seed: 1
sim:
  robot: {kind: steady_hand, tool: {shaft_length: 0.06}}   # the handle above the cavity's top
  phantom:
    kind: sinus
    seed: 0
    position: [0.005689, 0.001136, 0.129802]   # floor 2 mm under the tip
    collide: false
    port: {point: [0.0, 0.0, 0.143], axis: [0, 0, 1], radius: 0.009}   # the shaft's way in, 33 mm up: open in the true mesh
  registration: {fiducial_error: 0.0003, seed: 1}
scaling:
  mode: cooperative
  admittance: {alpha: 0.004, gamma: 500.0}   # the admittance loop against the 51 g handle: gain margin 2.2
controller:
  objectives: {tip_tracking: {position_weight: 1.0, orientation_weight: 0.1}, joint_motion: {weight: 0.01}}
  constraints:
    # the whole shaft (a shorter boundary is refused: the rest would go unguarded)
    - {kind: phantom_boundary, name: walls, shaft_length: 0.06, threshold: 0.002, margin: 0.0005}
operator:
  # the ceiling above the strongest push (4 N): the push is the hand's, uncut
  hand: {stiffness: 150.0, damping: 5.0, max_velocity: 0.01, force_ceiling: 6.0}
  script:
    - {hold: 0.2}
    - {push: [0, 0, -1], force: 2.0, duration: 1.0}
