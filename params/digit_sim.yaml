# Parameters of the digit_sim node (nodes/digit_sim/src/node.rs): the simulated Digit driver.
#   cargo run --release -p digit_sim --features node --bin digit_sim -- --ros-args --params-file params/digit_sim.yaml
digit_sim:
  ros__parameters:
    joint_state_rate_hz: 50.0   # /joint_states (sensor_msgs/JointState), Hz of simulated time
    odom_rate_hz: 50.0          # /odom (nav_msgs/Odometry) and /tf
    imu_rate_hz: 50.0           # /imu (sensor_msgs/Imu)
    real_time: true             # false: as fast as the CPU allows
    hold_timeout_s: 0.5         # no /joint_targets for this long: hold the pose with damping
    max_sim_seconds: 0.0        # 0: run until shut down
    odom_frame: odom
