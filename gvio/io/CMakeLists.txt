# ROS 1 bag support (VIODE and any stereo+IMU bag) uses Debian's ROS 1 libraries. They are
# found by hand: Debian's rosbag_storage.pc needs a pluginlib.pc that Debian does not ship,
# and its CMake config pulls in ament. Their headers and libraries stay private to gvio_io.
option(GVIO_WITH_ROSBAG "Read/write ROS 1 bags when the ROS 1 libraries are found" ON)
set(gvio_rosbag_found FALSE)
if(GVIO_WITH_ROSBAG)
  find_path(GVIO_ROSBAG_INCLUDE rosbag/bag.h)
  find_path(GVIO_SENSOR_MSGS_INCLUDE sensor_msgs/Image.h)
  find_path(GVIO_NAV_MSGS_INCLUDE nav_msgs/Odometry.h)
  # rosbag/bag.h includes pluginlib, which includes class_loader and ROS 2's rcpputils.
  find_path(GVIO_PLUGINLIB_INCLUDE pluginlib/class_loader.hpp PATH_SUFFIXES pluginlib)
  find_path(GVIO_CLASS_LOADER_INCLUDE class_loader/class_loader.hpp PATH_SUFFIXES class_loader)
  find_path(GVIO_RCPPUTILS_INCLUDE rcpputils/shared_library.hpp PATH_SUFFIXES rcpputils)
  find_path(GVIO_RCUTILS_INCLUDE rcutils/types.h PATH_SUFFIXES rcutils)
  find_path(GVIO_AMENT_INDEX_INCLUDE ament_index_cpp/get_resource.hpp PATH_SUFFIXES ament_index_cpp)
  set(gvio_ros_libs)
  set(gvio_ros_missing)
  foreach(lib rosbag_storage roscpp_serialization rostime cpp_common console_bridge boost_filesystem)
    find_library(GVIO_LIB_${lib} ${lib})
    if(GVIO_LIB_${lib})
      list(APPEND gvio_ros_libs ${GVIO_LIB_${lib}})
    else()
      list(APPEND gvio_ros_missing lib${lib})
    endif()
  endforeach()
  foreach(v ROSBAG SENSOR_MSGS NAV_MSGS PLUGINLIB CLASS_LOADER RCPPUTILS RCUTILS AMENT_INDEX)
    if(NOT GVIO_${v}_INCLUDE)
      list(APPEND gvio_ros_missing "${v} headers")
    endif()
  endforeach()
  if(gvio_ros_missing)
    message(STATUS "gvio: ROS bag support OFF (missing: ${gvio_ros_missing}); install "
                   "librosbag-storage-dev libsensor-msgs-dev libnav-msgs-dev (scripts/setup.sh)")
  else()
    set(gvio_rosbag_found TRUE)
    message(STATUS "gvio: ROS bag support ON (Debian ROS 1 libraries)")
  endif()
else()
  message(STATUS "gvio: ROS bag support OFF (GVIO_WITH_ROSBAG=OFF)")
endif()

if(gvio_rosbag_found)
  set(gvio_rosbag_source ros_messages.cpp rosbag_decode.cpp rosbag_read.cpp rosbag_write.cpp)
else()
  set(gvio_rosbag_source rosbag_io_missing.cpp)
endif()

gvio_module(NAME io
  SOURCES text_util.cpp image_io.cpp euroc_reader.cpp trajectory_io.cpp dataset_config.cpp
          fourseasons_reader.cpp dataset_open.cpp dataset_catalog.cpp
          ${gvio_rosbag_source}
  DEPS gvio_core ${OpenCV_LIBS})
if(gvio_rosbag_found)
  target_include_directories(gvio_io SYSTEM PRIVATE
    ${GVIO_ROSBAG_INCLUDE} ${GVIO_SENSOR_MSGS_INCLUDE} ${GVIO_NAV_MSGS_INCLUDE}
    ${GVIO_PLUGINLIB_INCLUDE} ${GVIO_CLASS_LOADER_INCLUDE} ${GVIO_RCPPUTILS_INCLUDE}
    ${GVIO_RCUTILS_INCLUDE} ${GVIO_AMENT_INDEX_INCLUDE})
  target_link_libraries(gvio_io PRIVATE ${gvio_ros_libs})
endif()
# gvio/ros (the live node) reuses ros_messages.hpp and needs these paths.
set(GVIO_ROSBAG_FOUND ${gvio_rosbag_found} PARENT_SCOPE)
set(GVIO_ROS_MSG_INCLUDES ${GVIO_SENSOR_MSGS_INCLUDE} ${GVIO_NAV_MSGS_INCLUDE} PARENT_SCOPE)
