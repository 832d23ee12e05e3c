# Parameters of the policy_runner node (nodes/policy_runner/src/node.rs): a trained skill in
# closed loop on a Digit driver's topics.
#   cargo run --release -p policy_runner --features node --bin policy_runner -- --ros-args --params-file params/policy_runner.yaml -p skill:=raise_right_hand
policy_runner:
  ros__parameters:
    skill: ""                 # started at once (library name or directory); "" waits for 'start NAME' on /policy_command
    control_rate_hz: 50.0     # the policy's rate (it was trained at 50 Hz)
    max_state_age_s: 0.1      # older /joint_states or /odom: hold the last targets, report STALE
    blend_s: 0.25             # smooth blend into a new skill (and back from a hold); 0.5 made the wave fall
    max_step_rad: 0.2         # largest change of a motor target per period (0.2 rad in 20 ms ≈ 10 rad/s, about the slowest motor limit, 9–20 rad/s)
    command_topic: ""         # e.g. forward_position_controller/commands (std_msgs/Float64MultiArray)
    command_joint_order: []   # that array's joint order (the controller's joints); [] = the motor order of /joint_targets
    status_rate_hz: 2.0       # /diagnostics (diagnostic_msgs/DiagnosticArray)
    max_seconds: 0.0          # 0: run until shut down
    follow_skill_ready: false # start each skill the trainer announces on /skill_ready (wia launch turns it on)
    skill_roots: []           # directories besides the skill library's roots that /policy_command and /skill_ready may load from
