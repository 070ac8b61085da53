# Freehand against the steady-hand robot, with and without guidance, on the skull phantom's
# path wire (seed slide 60, from Li and colleagues). 5 subjects (operator.subject: their tremor, drift,
# visual delay and speed drawn from docs/operator.md's distributions) x 5 trials each, the same
# subjects and seeds in every condition, so that the comparisons are paired. The operator traces
# 3 cm of the wire 3 mm above it as it sees it; `guided` knows the wire through a registration
# with error (docs/registration.md), as a real system does. The seed's table sits beside ours.
study:
  name: path_tracing
  base: ../sessions/skull_path_tracing.yaml
  subjects: 5
  trials: 5
  duration: 24.0     # s: the slowest subject finishes the 3 cm trace_path (11.6 s at the default speed)
conditions:
  freehand:
    base: ../sessions/freehand_path_tracing.yaml     # the hand alone holds the tool
  cooperative:
    unset: [controller.constraints]                  # the steady-hand robot, no fixture
  guided:
    set:
      sim.registration: {fiducial_error: 0.0003, seed: 7}   # the wire constraint, registered
metrics:
  - path_error_mean_m
  - path_error_sd_m
  - path_error_max_m
  - completion_s
  - time_outside_tube_s
  - tremor_rms_m
  - controller_failures
  - safety_events
comparisons:
  - [freehand, guided]
  - [cooperative, guided]
  - [freehand, cooperative]
seed_table:
  slide: 60
  source: "M. Li et al., seed slide 60: 5 trials, robot guidance against free hand"
  columns:
    # The seed's error ± is the SD of its error samples within the trials (its five trial means,
    # 1.632-2.119 mm, have an SD of 0.21 mm); its time ± is the SD across trials, as ours.
    path_error_mean_m: {label: "error (mm)", scale: 1000.0, spread: path_error_sd_m}
    completion_s: {label: "time (s)", scale: 1.0}
  rows:
    freehand: {label: "free hand", path_error_mean_m: [1.819, 1.126], completion_s: [26.611, 1.863]}
    guided: {label: "robot guidance", path_error_mean_m: [0.763, 0.395], completion_s: [17.237, 1.848]}
