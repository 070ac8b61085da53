# yaml-language-server: $schema=../schemas/session.schema.json
# Cooperative membrane peel on the steady-hand robot: the flap, lifted at about 90 degrees,
# peels at about 0.4 mm/s up to a strongly attached patch, where the 7 mN tip-force limit keeps
# it from tearing (the same script without the limit tears it). SI units. uForce scaling
# (gamma 250) and the limit act on the operator's handle force. The flap, 50 % strained as it
# peels, does so below G_c w / (1 - cos theta), the inextensible threshold (Kendall's balance,
# docs/tissue.md); clinical peeling runs at 0.1-0.5 mm/s. The
# adhesion G_c w varies along the path (a lognormal field, mean 4 mN, CV 0.2), and the patch
# (x6) lies 5.2 mm along it. There the front arrests and the tension rises: the limit holds it
# below the 9 mN tensile strength (no tear, 5.2 mm peeled, 4.78 mN at most); without the limit
# (`scaling.limit: null`) the operator pulls on to 9 mN and tears the membrane (docs/tissue.md).
# The tip sensor is the default FBG tool (docs/sensing.md): the flap pulls nearly along the
# vertical shaft, where it reads 2 mN SD (0.25 mN across). The limit's estimate then has
# 0.71 mN SD (4 SDs: 2.8 mN, under the 7 mN limit, so it is admitted) and the limit is held
# with a guard of 4 estimate SDs less its 10 % margin: at 4.5 mN (docs/safety.md). Its
# spring backs off at 5 mm/s at most, the speed ramp's step (a tenth of the stages' 50 mm/s
# per cycle): at the loop's largest stable speed (24 mm/s) the estimate's noise drove
# back-offs the ramp cut 290 times.
session:
  name: membrane_peel
  mode: cooperative
  duration: 32.0
  seed: 1
sim:
  robot: {kind: steady_hand}
  tip_sensor: {transverse: {noise: 0.00025, range: 0.02}, axial: {noise: 0.002, range: 0.02}}  # the FBG tool's defaults
  handle_sensor: {noise: 0.005}
  tissue:
    kind: membrane
    front: [0.0005, 0.0, 0.139]    # 0.5 mm ahead of and 1 mm below the grasp (the tip at start)
    path: {line: [1, 0, 0]}        # the front peels along +x
    adhesion_hard: 0.004           # G_c w (N), the field's mean
    adhesion_soft: 0.004
    tensile_strength: 0.009
    substrate: {stiffness: 754.247, exponent: 1.5, damping: 2.0, normal: [0, 0, 1]}   # the retina under it (docs/tissue.md)
    adhesion_field:
      cv: 0.2
      correlation_length: 0.001
      seed: 3
      extent: 0.02
      patches: [{position: 0.0052, length: 0.002, factor: 6.0}]
scaling:
  mode: cooperative
  admittance: {alpha: 0.002, gamma: 250.0}
  limit: {f_max: 0.007, f_spring: 0.0015, spring_speed: 0.005}
controller:
  objectives: {tip_tracking: {position_weight: 1.0, orientation_weight: 0.1}, joint_motion: {weight: 0.01}}
operator:
  hand: {stiffness: 200.0, damping: 5.0, tremor_amplitude: 2.0e-5, reaction_delay: 0.05}
  script:
    - {hold: 0.5}
    - {move_by: [0.010, 0.0, 0.022], speed: 0.00045}   # up and over the front: 0.40-0.44 mm/s of peel
    - {hold: 1.0}
