// gvio built without roscpp: `gvio ros` says what to install.
#include <stdexcept>

#include "gvio/ros/ros_node.hpp"

namespace gvio {

namespace {
[[noreturn]] void missing() {
  throw std::runtime_error(
      "gvio was built without ROS 1: install libroscpp-dev libtf2-ros-dev libnav-msgs-dev "
      "libdiagnostic-msgs-dev (scripts/setup.sh does) and rebuild");
}
}  // namespace

bool rosNodeSupported() { return false; }
bool rosInit(const std::vector<std::string>&, const std::string&, const std::atomic<bool>*) {
  missing();
}
RosParams rosPrivateParams(const std::vector<std::string>&) { missing(); }
RosSession runRosSession(const SystemConfig&, const RosConfig&, std::optional<RigCalibration>,
                         const ImuCalibration&, const std::function<void(Runner&)>&,
                         const std::atomic<bool>*) {
  missing();
}

}  // namespace gvio
