cmake_minimum_required(VERSION 3.8)
project(avalon_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)

# CONFIGURE_DEPENDS: a .msg/.srv added after the first build re-runs the configure step;
# a plain glob is evaluated once and an incremental build would miss the new interface.
file(GLOB _msgs CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} msg/*.msg)
file(GLOB _srvs CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} srv/*.srv)

rosidl_generate_interfaces(${PROJECT_NAME}
  ${_msgs}
  ${_srvs}
  DEPENDENCIES std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
