# yaml-language-server: $schema=../schemas/session.schema.json
# Steady-hand work inside the sinus-like cavity (327,680 triangles): anatomy boundary
# constraints (seed slides 49-54) keep the whole 60 mm shaft 0.5 mm off the walls inside the
# cavity (its model opened at the port like the physics' copy; above the port's plane the shaft
# is out of it) while the operator pushes down and sideways into them. The walls also push back in the
# physics (collide: true, on a 20,480-triangle copy): the 60 mm shaft enters through a port
# opened in the roof, and the handle stays above the cavity (phantom/contact: none).
session:
  name: sinus_forbidden_region
  mode: cooperative
  duration: 4.0
  seed: 4
sim:
  robot: {kind: steady_hand, tool: {shaft_length: 0.06}}   # the handle above the cavity's top
  phantom:
    kind: sinus
    seed: 0
    position: [0.005689, 0.001136, 0.129802]   # floor 2 mm under the tip
    collide: true
    port: {point: [0.0, 0.0, 0.143], axis: [0, 0, 1], radius: 0.009}   # the shaft's way in, 33 mm up
scaling:
  mode: cooperative
  admittance: {alpha: 0.004, gamma: 500.0}   # the admittance loop against the 51 g handle: gain margin 2.2
controller:
  objectives: {tip_tracking: {position_weight: 1.0, orientation_weight: 0.1}, joint_motion: {weight: 0.01}}
  constraints:
    - {kind: phantom_boundary, name: walls, shaft_length: 0.06, threshold: 0.002, margin: 0.0005}
operator:
  hand: {stiffness: 150.0, damping: 5.0, max_velocity: 0.01}
  script:
    - {hold: 0.2}
    - {move_by: [0.004, 0.002, -0.006], speed: 0.004}
    - {move_by: [-0.01, 0.0, 0.0], speed: 0.004}
    - {hold: 0.5}
