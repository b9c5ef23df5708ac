// ROS 1 bags, read through Debian's rosbag_storage with the reader's own checks around it:
// the topic list, then the dataset reader (EuRoC's topic names and rig) for up to 400 events.
#include "fuzz/fuzz_common.hpp"
#include "gvio/core/calibration.hpp"
#include "gvio/io/rosbag_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = gvio::fuzz::writeInput(data, size, "input.bag");
  try {
    (void)gvio::listBagTopics(path);
  } catch (const std::exception&) {
  }
  try {
    gvio::RosbagReaderOptions opt;
    opt.gt_topic = "";
    gvio::RosbagReader reader(path, gvio::eurocRig(), opt);
    gvio::DatasetEvent ev;
    for (int i = 0; i < 400 && reader.next(&ev); ++i) {
    }
  } catch (const std::exception&) {
  }
  return 0;
}
