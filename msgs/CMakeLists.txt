cmake_minimum_required(VERSION 3.8)
project(magscan_msgs)

# The ROS 2 interface package for magscan's own messages, so that rclpy/rclcpp users can
# subscribe to /coverage and /episode after `colcon build`. The Rust crate in this folder
# (Cargo.toml, src/) carries the same types and is independent of this build.

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Coverage.msg"
  "msg/Episode.msg"
  DEPENDENCIES builtin_interfaces std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
