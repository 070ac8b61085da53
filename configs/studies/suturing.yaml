# Suturing with virtual fixtures against manual suturing (seed slides 63-68, docs/study_suturing.md).
# 4 subjects (operator.subject: their tremor, drift, visual delay and speed drawn from
# docs/operator.md's distributions) x 5 trials, as the seed's "4 users 5 trials each", the same
# subjects and seeds in both conditions (paired). `fixtures`: the task sequence of virtual
# fixtures guides the needle through approach, alignment, puncture and bite, aimed at the pad as
# its registration knows it (0.3 mm per fiducial axis); `manual`: the same
# arm, needle and pad without the fixtures (freehand mode refuses tissues: the gap is in
# docs/study_suturing.md). Metrics: the distance from the marked entry and exit points to where
# the needle point crosses the pad's surface.
study:
  name: suturing
  base: ../sessions/suturing_fixtures.yaml
  subjects: 4
  trials: 5
conditions:
  fixtures: {}
  manual:
    base: ../sessions/suturing_manual.yaml
metrics:
  - entry_error_m
  - exit_error_m
  - task_completed
  - controller_failures
  - safety_events
comparisons:
  - [manual, fixtures]
seed_table:
  slide: 68
  source: "M. Li, A. Kapoor, seed slide 68: 4 users x 5 trials, errors measured by OptoTrak"
  columns:
    entry_error_m: {label: "entry (mm)", scale: 1000.0}
    exit_error_m: {label: "exit (mm)", scale: 1000.0}
  rows:
    fixtures: {label: "robot (virtual fixtures)", entry_error_m: [0.6375, 0.12], exit_error_m: [0.7742, 0.37]}
    manual: {label: "manual", exit_error_m: [2.1, 1.2]}
