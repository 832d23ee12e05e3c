# Builds the project's ROS 2 interfaces for rclpy/rclcpp users: `colcon build --packages-select wia_msgs`.
# The Rust twins of these messages and actions live in src/wia_msgs.rs; a test keeps them in sync.
cmake_minimum_required(VERSION 3.8)
project(wia_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

file(GLOB _msg_files RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}" "msg/*.msg")
file(GLOB _action_files RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}" "action/*.action")
rosidl_generate_interfaces(${PROJECT_NAME}
  ${_msg_files}
  ${_action_files}
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
