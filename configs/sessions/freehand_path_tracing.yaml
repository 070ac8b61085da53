# yaml-language-server: $schema=../schemas/session.schema.json
# Freehand path tracing over the skull phantom: the hand alone, with no robot and no guidance,
# traces 3 cm of the wire 3 mm above it as it sees it (0.15 s late, correcting what it sees),
# and the path distance shows what a hand achieves by itself (its lag, its drift, its tremor on
# the tip, unfiltered) against the guided steady-hand run of skull_path_tracing on the same wire. The instrument is a free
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
    - {trace_path: wire, offset: 0.003, length: 0.03, speed: 0.005}   # the wire as seen, 3 cm of it
    - {hold: 0.5}
