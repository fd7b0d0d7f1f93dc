cmake_minimum_required(VERSION 3.16)
project(hand_grip_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/HandleGeometry.msg"
  "msg/Contact.msg"
  "msg/GripEvaluation.msg"
  "msg/SearchProgress.msg"
  "msg/SearchOutcome.msg"
  "msg/ForceMeasurement.msg"
  "srv/EvaluateGrip.srv"
  "srv/LookupMaxForce.srv"
  "action/FindMaxForce.action"
  DEPENDENCIES builtin_interfaces geometry_msgs std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
