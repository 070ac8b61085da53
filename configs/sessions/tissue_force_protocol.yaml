# yaml-language-server: $schema=../schemas/session.schema.json
# Tissue force characterization (seed slide 95, Uneri et al., BioRob 2010): the steady-hand
# robot holds a constant tip force on a grasped membrane flap, stepped from 1 to 10 mN by 1 mN
# every 10 s, and the tool's position gives the flap's strain. The protocol (`force_steps`,
# docs/study_tissue_characterization.md) holds gamma x the level at the handle: uForce's
# admittance x_dot = alpha (F_h - gamma F_t) then rests where the tip force is the level. The
# pull runs along the flap, 45 degrees up and back from the front (Kendall's peel threshold
# there is 6.9 mN for this 2 mm flap on its 4 mN adhesion, below its 9 mN tensile strength:
# docs/tissue.md), so the characteristic curve shows the toe (to 2 mN), the linear region and
# failure (the front peels, or the flap tears). The tip-force limit lies above the top level:
# 17 mN holds the estimate to 15.5 mN (its guard, docs/safety.md), and a level to 10.9 mN (less
# 4 estimate SDs over the pull's axis share, 1/sqrt(2)); a limit that would cut the 10 mN level
# is refused at load. After the protocol, or once it ended early (the tip moved 5 mm, or the
# flap tore: the flap gave way), the hand lets go.
session:
  name: tissue_force_protocol
  mode: cooperative
  duration: 100.0
  seed: 1
sim:
  robot: {kind: steady_hand}
  tip_sensor: {transverse: {noise: 0.00025, range: 0.02}, axial: {noise: 0.002, range: 0.02}}  # the FBG tool's defaults
  handle_sensor: {noise: 0.005}
  tissue:
    kind: membrane
    front: [0.00141421, 0.0, 0.13858579]   # 2 mm from the grasp (the tip at start), 45 degrees down and ahead
    path: {line: [1, 0, 0]}                # the front peels along +x
    adhesion_hard: 0.004                   # G_c w (N), the field's mean (docs/tissue.md)
    adhesion_soft: 0.004
    tensile_strength: 0.009
    substrate: {stiffness: 754.247, exponent: 1.5, damping: 2.0, normal: [0, 0, 1]}   # the retina under it
    adhesion_field: {cv: 0.0, correlation_length: 0.001, seed: 1, extent: 0.02}      # uniform; the study varies it
scaling:
  mode: cooperative
  admittance: {alpha: 0.002, gamma: 250.0}
  limit: {f_max: 0.017, f_spring: 0.0015, spring_speed: 0.005}
controller:
  objectives: {tip_tracking: {position_weight: 1.0, orientation_weight: 0.1}, joint_motion: {weight: 0.01}}
operator:
  hand: {stiffness: 200.0, damping: 5.0, tremor_amplitude: 2.0e-5, reaction_delay: 0.05}
  script:
    - {force_steps: [-1, 0, 1], start: 0.001, step: 0.001, stop: 0.010, dwell: 10.0, travel: 0.005}
    - {release: 1.0}
