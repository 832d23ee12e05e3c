# Parameters of the retarget node (human motion → Digit reference motion).
retarget:
  ros__parameters:
    # Where <prompt slug>.ref.json files are written (created if missing).
    output_dir: references
    # Reference (control) rate, Hz.
    fps: 50.0
    # SQP iterations per frame (each a clarabel QP), warm-started from the previous frame.
    max_iterations: 3
    # Frame of the base trajectory on reference_base_trajectory.
    world_frame: world
    # A frame whose end-effector error exceeds this is reported as unreachable, metres.
    unreachable_error_m: 0.05
    # Clips waiting while one is solved; more are refused (a reference_ready with the reason).
    max_queued: 8
