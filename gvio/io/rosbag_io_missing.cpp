// Built when the ROS 1 bag libraries were not found (see gvio/io/CMakeLists.txt).
#include <stdexcept>

#include "gvio/io/rosbag_io.hpp"

namespace gvio {

namespace {
[[noreturn]] void missing(const std::string& path) {
  throw std::runtime_error(path +
                           ": ROS bag support is not built (install librosbag-storage-dev, "
                           "libsensor-msgs-dev and libnav-msgs-dev, e.g. scripts/setup.sh, and "
                           "re-run cmake)");
}
}  // namespace

bool rosbagSupported() { return false; }
std::vector<BagTopicInfo> listBagTopics(const std::string& path) { missing(path); }
std::vector<ImuSample> readBagImu(const std::string& path, const std::string&, std::vector<std::string>*) {
  missing(path);
}
std::vector<StampedPose> readBagPoses(const std::string& path, const std::string&) { missing(path); }
std::vector<BagImage> readBagImages(const std::string& path, const std::string&, size_t) { missing(path); }

struct RosbagReader::Impl {};
RosbagReader::RosbagReader(const std::string& bag_path, const RigCalibration&,
                           const RosbagReaderOptions&) {
  missing(bag_path);
}
RosbagReader::~RosbagReader() = default;
bool RosbagReader::next(DatasetEvent*) { return false; }
const RigCalibration& RosbagReader::calibration() const {
  static const RigCalibration none;
  return none;
}
size_t RosbagReader::numFrames() const { return 0; }
std::optional<std::string> RosbagReader::groundTruthPath() const { return std::nullopt; }
std::vector<std::string> RosbagReader::warnings() const { return {}; }
std::string RosbagReader::name() const { return ""; }
const std::vector<StampedPose>& RosbagReader::groundTruth() const {
  static const std::vector<StampedPose> none;
  return none;
}
size_t RosbagReader::numImuSamples() const { return 0; }
double RosbagReader::imuRateHz() const { return 0; }
double RosbagReader::cameraRateHz() const { return 0; }

size_t writeRosbag(const std::string& path, DatasetReader&, const std::vector<GroundTruthState>&,
                   const RosbagWriteOptions&) {
  missing(path);
}

size_t convertToRosbag(const std::string&, const std::string& bag_path, const RosbagWriteOptions&) {
  missing(bag_path);
}

}  // namespace gvio
