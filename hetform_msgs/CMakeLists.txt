cmake_minimum_required(VERSION 3.16)
project(hetform_msgs)
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/BodyMotion.msg"
  "msg/RelativePose.msg"
  "msg/ControlInput.msg"
  "msg/FormationStatus.msg"
  "msg/VehicleState.msg"
  "msg/GroundTruth.msg"
  "msg/AgentEvent.msg"
  "msg/RunStats.msg"
  DEPENDENCIES std_msgs)
ament_export_dependencies(rosidl_default_runtime)

# The PyPI wheels' imported <pkg>__rosidl_generator_py targets carry the wheel build host's
# include directories, so generation fails with "includes non-existent path" unless they are
# pointed at this interpreter's headers. Must come after rosidl_generate_interfaces, which finds
# further dependencies.
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module NumPy)
get_directory_property(_imported IMPORTED_TARGETS)
foreach(_t IN LISTS _imported)
  if(_t MATCHES "__rosidl_generator_py$")
    set_target_properties(${_t} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES
      "${Python3_INCLUDE_DIRS};${Python3_NumPy_INCLUDE_DIRS}")
  endif()
endforeach()
ament_package()
