# yaml-language-server: $schema=../schemas/session.schema.json
# Freehand path tracing over the skull phantom: the hand alone, with no robot and no guidance,
# follows the wire's course 3 mm above it, and the path distance shows what a hand achieves by
# itself (its lag, its stop-and-go from point to point, its tremor on the tip, unfiltered) against
# the guided steady-hand run of skull_path_tracing on the same wire. The instrument is a free
# body gripped at its handle (docs/freehand.md).
session:
  name: freehand_path_tracing
  mode: freehand
  duration: 8.0
  seed: 3
sim:
  phantom: {kind: skull, seed: 0, position: [-0.000235, 0.0, 0.072702]}   # the curve's top at the tip
freehand:
  wire_offset: 0.003   # the task path: the wire 3 mm outward, as skull_path_tracing's guidance
operator:
  hand: {stiffness: 150.0, damping: 5.0, max_velocity: 0.01}
  script:
    - {hold: 0.3}
    - follow:   # points of the task path (the wire 3 mm out), about 5 mm apart
        - [0.00480, 0.00081, 0.13990]
        - [0.00922, 0.00270, 0.13960]
        - [0.01345, 0.00478, 0.13911]
        - [0.01803, 0.00602, 0.13845]
        - [0.02324, 0.00551, 0.13761]
        - [0.02866, 0.00270, 0.13660]
      speed: 0.005
    - {hold: 0.5}
