# gvio ros: the live source (ROS-free, always built and tested) and, when Debian's roscpp is
# found, the ROS 1 node (the only sources here that include roscpp). Found through
# pkg-config (Debian ships roscpp.pc and friends); without it the node is
# ros_node_missing.cpp and `gvio ros` says what to install.
option(GVIO_WITH_ROS "Build the ROS 1 node (gvio ros) when roscpp is found" ON)
set(gvio_roscpp_found FALSE)
if(GVIO_WITH_ROS AND GVIO_ROSBAG_FOUND)
  find_package(PkgConfig QUIET)
  if(PKG_CONFIG_FOUND)
    pkg_check_modules(GVIO_ROSCPP QUIET IMPORTED_TARGET roscpp tf2_ros)
  endif()
  find_path(GVIO_DIAGNOSTIC_MSGS_INCLUDE diagnostic_msgs/DiagnosticArray.h)
  if(GVIO_ROSCPP_FOUND AND GVIO_DIAGNOSTIC_MSGS_INCLUDE)
    set(gvio_roscpp_found TRUE)
    message(STATUS "gvio: ROS 1 node ON (roscpp ${GVIO_ROSCPP_roscpp_VERSION})")
  else()
    message(STATUS "gvio: ROS 1 node OFF (roscpp, tf2_ros or diagnostic_msgs not found); install "
                   "libroscpp-dev libtf2-ros-dev libdiagnostic-msgs-dev (scripts/setup.sh)")
  endif()
elseif(GVIO_WITH_ROS)
  message(STATUS "gvio: ROS 1 node OFF (needs the ROS bag support's message libraries)")
endif()
set(GVIO_ROSCPP_FOUND ${gvio_roscpp_found} PARENT_SCOPE)

if(gvio_roscpp_found)
  set(gvio_ros_node_source ros_node.cpp ros_camera_info.cpp)
else()
  set(gvio_ros_node_source ros_node_missing.cpp)
endif()
gvio_module(NAME ros
  SOURCES live_source.cpp imu_propagator.cpp ros_config.cpp ${gvio_ros_node_source}
  DEPS gvio_core gvio_io gvio_pipeline nlohmann_json::nlohmann_json
  TEST_DEPS gvio_sim gvio_testing)
if(gvio_roscpp_found)
  target_link_libraries(gvio_ros PRIVATE PkgConfig::GVIO_ROSCPP)
  target_include_directories(gvio_ros SYSTEM PRIVATE ${GVIO_ROS_MSG_INCLUDES}
                             ${GVIO_DIAGNOSTIC_MSGS_INCLUDE})
  if(TARGET gvio_ros_tests)
    target_link_libraries(gvio_ros_tests PRIVATE PkgConfig::GVIO_ROSCPP)
    target_compile_definitions(gvio_ros_tests PRIVATE GVIO_HAVE_ROSCPP)
  endif()
endif()

# The integration test (docs/ros.md): rosmaster on a free port, the node, `rosbag play` of a
# simulated bag at 1x and 2x, `rosbag record` of the odometry, compared with `gvio run` on
# the same bag; bad messages published at the node. Skipped (77) without the ROS tools.
if(GVIO_BUILD_TESTS AND gvio_roscpp_found)
  add_test(NAME ros.integration
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test/ros_integration_test.sh
                   $<TARGET_FILE:gvio> ${CMAKE_BINARY_DIR}/ros_integration_test)
  set_tests_properties(ros.integration PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900
                       RUN_SERIAL TRUE)
endif()
