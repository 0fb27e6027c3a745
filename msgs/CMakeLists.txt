# uav_mpc_msgs: ROS 2 message definitions of the UAV MPC mission planner.
#
# Two ways to build it (see README.md):
#  * colcon on a normal ROS 2 Jazzy install: plain ament_cmake + rosidl, nothing special.
#  * pip + scikit-build-core into a venv holding the ros-jazzy-* wheels (SKBUILD is set):
#    two workarounds, both inside if(SKBUILD), adapt the wheels' CMake files to this machine.
cmake_minimum_required(VERSION 3.20)  # 3.19+ for cmake_language(DEFER)
project(uav_mpc_msgs)

if(SKBUILD)
  # Find this interpreter (scikit-build-core passes Python3_EXECUTABLE) and NumPy's headers.
  find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module NumPy)

  # Workaround 1: let CMake and ament find the packages installed in the venv.
  # Without ENV{AMENT_PREFIX_PATH}, configure fails with "No 'rosidl_typesupport_c' found".
  execute_process(
    COMMAND "${Python3_EXECUTABLE}" -c "import sys; print(sys.prefix)"
    OUTPUT_VARIABLE _venv_prefix OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
  list(PREPEND CMAKE_PREFIX_PATH "${_venv_prefix}")
  if(DEFINED ENV{AMENT_PREFIX_PATH} AND NOT "$ENV{AMENT_PREFIX_PATH}" STREQUAL "")
    set(ENV{AMENT_PREFIX_PATH} "${_venv_prefix}:$ENV{AMENT_PREFIX_PATH}")
  else()
    set(ENV{AMENT_PREFIX_PATH} "${_venv_prefix}")
  endif()

  # Workaround 2: the wheels' exported *__rosidl_generator_py targets name the include
  # directories of the machine that built them (/opt/python/...), which do not exist here
  # ("Imported target ... includes non-existent path"). At the end of configure, drop those
  # entries from every imported target and add this interpreter's Python and NumPy headers.
  function(uav_mpc_msgs_fix_imported_includes)
    get_property(_targets DIRECTORY "${CMAKE_SOURCE_DIR}" PROPERTY IMPORTED_TARGETS)
    foreach(_t IN LISTS _targets)
      get_target_property(_dirs ${_t} INTERFACE_INCLUDE_DIRECTORIES)
      if(NOT _dirs)
        continue()
      endif()
      set(_kept ${_dirs})
      list(FILTER _kept EXCLUDE REGEX "^/opt/python/")
      if(NOT "${_kept}" STREQUAL "${_dirs}")
        list(APPEND _kept ${Python3_INCLUDE_DIRS} ${Python3_NumPy_INCLUDE_DIRS})
        list(REMOVE_DUPLICATES _kept)
        set_target_properties(${_t} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_kept}")
      endif()
    endforeach()
  endfunction()
  cmake_language(DEFER DIRECTORY "${CMAKE_SOURCE_DIR}" CALL uav_mpc_msgs_fix_imported_includes)
endif()

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(action_msgs REQUIRED)

# Generate C, C++ and Python code plus type support for the messages and the action.
rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/EnemyState.msg"
  "msg/EnemyArray.msg"
  "msg/PlannerStatus.msg"
  "msg/MissionStatus.msg"
  "msg/MissionScenario.msg"
  "msg/MissionTarget.msg"
  "msg/FleetPlan.msg"
  "msg/EstimateCovariance.msg"
  "action/FlyMission.action"
  DEPENDENCIES std_msgs geometry_msgs action_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
