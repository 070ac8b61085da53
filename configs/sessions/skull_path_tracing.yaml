# yaml-language-server: $schema=../schemas/session.schema.json
# Steady-hand path tracing over the skull phantom: the operator traces 3 cm of the embedded
# path wire as it sees it, 3 mm above it, correcting what it sees of the tip (0.15 s late),
# with tremor and drift, and a guidance constraint (seed slide 62, move along a curve) keeps
# the tip on that curve wherever the hand leans (docs/operator.md).
session:
  name: skull_path_tracing
  mode: cooperative
  duration: 8.0
  seed: 3
sim:
  robot: {kind: steady_hand}
  phantom: {kind: skull, seed: 0, position: [-0.000235, 0.0, 0.072702]}   # the curve's top at the tip
scaling:
  mode: cooperative
  admittance: {alpha: 0.004, gamma: 500.0}   # the admittance loop against the 51 g handle: gain margin 2.2
controller:
  objectives: {tip_tracking: {position_weight: 1.0, orientation_weight: 0.1}, joint_motion: {weight: 0.01}}
  constraints:
    - {kind: phantom_wire, name: wire, offset: 0.003, tolerance: 5.0e-5}
operator:
  hand: {stiffness: 150.0, damping: 5.0, max_velocity: 0.01}
  script:
    - {hold: 0.3}
    - {trace_path: wire, offset: 0.003, length: 0.03, speed: 0.005}   # the wire as seen, 3 cm of it
    - {hold: 0.5}
