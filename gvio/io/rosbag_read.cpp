// Reading ROS 1 bags: the record walk before the library opens a bag, topic listing, the
// readBag* helpers and RosbagReader (a DatasetReader over a bag).
#include <console_bridge/console.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <stdexcept>

#include "gvio/io/euroc_reader.hpp"
#include "gvio/io/image_io.hpp"
#include "gvio/io/rosbag_decode.hpp"
#include "gvio/io/warning_tally.hpp"
#include "gvio/io/rosbag_io.hpp"

namespace gvio {

namespace fs = std::filesystem;
using namespace rosbag_detail;

bool rosbagSupported() { return true; }

namespace {

// Walks the top-level records of a V2.0 bag (each: u32 header length, header, u32 data
// length, data) before rosbag_storage opens it: the library allocates whatever length a
// record claims before it looks at the file's size (a 13 KB bag claiming a 2.3 GB header
// took 2.3 GB, found by fuzz_rosbag), and follows the bag header's index_pos and the chunk
// infos' chunk_pos wherever they point. Every length must fit in the file and both positions
// must be record starts. Throws naming the file and the byte offset. Files that are not
// V2.0 bags are left to the library's own message.
void checkBagRecords(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  const uint64_t size = fs::file_size(path);
  // The library's own version test: the first line, "#ROS<word> V<major>.<minor>" (it takes
  // "#ROSBGA V2.0" as a 2.0 bag too, found by fuzz_rosbag).
  std::string line;
  if (!std::getline(in, line) || line.size() > 4096) return;
  char word[64] = {};
  int major = 0, minor = 0;
  if (std::sscanf(line.c_str(), "#ROS%63s V%d.%d", word, &major, &minor) != 3 || major != 2 ||
      minor != 0)
    return;
  const uint64_t first = line.size() + 1;
  const auto fail = [&](uint64_t at, const std::string& what) {
    throw std::runtime_error(path + ": not a readable ROS 1 bag (record at byte " +
                             std::to_string(at) + ": " + what + "; the file has " +
                             std::to_string(size) +
                             " bytes); truncated or corrupted files fail here");
  };
  const auto u32 = [&](uint64_t at) {
    uint8_t b[4];
    in.seekg(static_cast<std::streamoff>(at));
    if (!in.read(reinterpret_cast<char*>(b), 4)) fail(at, "cut inside a length");
    return uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 | uint32_t(b[3]) << 24;
  };
  // The header's fields (u32 length, "name=value"): its op, and the u64 position it points
  // to (index_pos of the bag header, chunk_pos of a chunk info; UINT64_MAX when none).
  const auto fields = [&](uint64_t at, uint32_t len, uint8_t* op, uint64_t* ref) {
    std::string h(len, '\0');
    in.seekg(static_cast<std::streamoff>(at));
    if (!in.read(h.data(), len)) fail(at, "cut inside its header");
    for (size_t i = 0; i + 4 <= h.size();) {
      const uint32_t fl = uint32_t(uint8_t(h[i])) | uint32_t(uint8_t(h[i + 1])) << 8 |
                          uint32_t(uint8_t(h[i + 2])) << 16 | uint32_t(uint8_t(h[i + 3])) << 24;
      if (fl > h.size() - i - 4)
        fail(at, "a header field of " + std::to_string(fl) + " bytes runs past its header");
      const std::string f = h.substr(i + 4, fl);
      const auto eq = f.find('=');
      if (eq != std::string::npos) {
        const std::string name = f.substr(0, eq), value = f.substr(eq + 1);
        if (name == "op" && value.size() == 1) *op = uint8_t(value[0]);
        if ((name == "index_pos" || name == "chunk_pos") && value.size() == 8) {
          uint64_t v = 0;
          for (int k = 7; k >= 0; --k) v = v << 8 | uint8_t(value[k]);
          *ref = v;
        }
      }
      i += 4 + fl;
    }
  };
  std::set<uint64_t> starts;
  std::vector<std::pair<uint64_t, uint64_t>> must_start;  // (referring record, position)
  for (uint64_t pos = first; pos < size;) {
    starts.insert(pos);
    const uint32_t hl = u32(pos);
    if (hl > size - pos - 4) fail(pos, "its header claims " + std::to_string(hl) + " bytes");
    uint8_t op = 0;
    uint64_t ref = UINT64_MAX;
    const uint8_t kBagHeader = 0x03, kChunkInfo = 0x06;
    fields(pos + 4, hl, &op, &ref);
    const uint64_t data_at = pos + 4 + hl;
    if (size - data_at < 4) fail(pos, "cut before its data length");
    const uint32_t dl = u32(data_at);
    if (dl > size - data_at - 4) fail(pos, "its data claims " + std::to_string(dl) + " bytes");
    if ((op == kBagHeader || op == kChunkInfo) && ref != UINT64_MAX &&
        !(op == kBagHeader && ref == 0))
      must_start.push_back({pos, ref});
    pos = data_at + 4 + dl;
  }
  for (const auto& [at, ref] : must_start)
    if (!starts.count(ref))
      fail(at, "it points to byte " + std::to_string(ref) + ", where no record starts");
}

void openBag(rosbag::Bag* bag, const std::string& path) {
  // The ROS libraries also log their errors to stderr; ours carry the same text.
  console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_NONE);
  if (!fs::is_regular_file(path)) throw std::runtime_error(path + ": no such bag file");
  checkBagRecords(path);
  try {
    bag->open(path, rosbag::bagmode::Read);
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": not a readable ROS 1 bag (" + e.what() +
                             "); truncated or corrupted files fail here");
  }
}

std::string topicList(const std::map<std::string, BagTopicInfo>& topics) {
  std::string s;
  for (const auto& [name, t] : topics) {
    s += (s.empty() ? "" : ", ") + name + " [" + t.type + ", " + std::to_string(t.messages) + "]";
  }
  return s.empty() ? "(none)" : s;
}

std::map<std::string, BagTopicInfo> topicsOf(rosbag::Bag& bag) {
  std::map<std::string, BagTopicInfo> out;
  rosbag::View view(bag);
  for (const rosbag::ConnectionInfo* c : view.getConnections()) {
    BagTopicInfo& t = out[c->topic];
    t.topic = c->topic;
    t.type = c->datatype;
  }
  for (auto& [name, t] : out) t.messages = rosbag::View(bag, rosbag::TopicQuery(name)).size();
  return out;
}

std::atomic<int> g_gt_counter{0};

}  // namespace

std::vector<BagTopicInfo> listBagTopics(const std::string& path) {
  rosbag::Bag bag;
  openBag(&bag, path);
  std::vector<BagTopicInfo> out;
  try {
    for (auto& [name, t] : topicsOf(bag)) out.push_back(t);
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": cannot read the bag's index (" + e.what() + ")");
  }
  return out;
}

namespace {
// Runs `body` on the opened bag; errors from the ROS libraries become "<path>: ..." ones.
template <typename F>
auto withBag(const std::string& path, const std::string& topic, const std::string& want, F body) {
  rosbag::Bag bag;
  openBag(&bag, path);
  try {
    const auto topics = topicsOf(bag);
    auto it = topics.find(topic);
    if (it == topics.end())
      throw std::runtime_error(path + ": no topic '" + topic +
                               "'; the bag has: " + topicList(topics));
    if (!want.empty() && want.find(it->second.type) == std::string::npos)
      throw std::runtime_error(path + ": topic '" + topic + "' is " + it->second.type +
                               ", expected " + want);
    return body(bag, it->second.type);
  } catch (const std::runtime_error& e) {
    if (std::string(e.what()).rfind(path, 0) == 0) throw;
    throw std::runtime_error(path + ": cannot read the bag (" + e.what() +
                             "); truncated or corrupted?");
  }
}
}  // namespace

std::vector<ImuSample> readBagImu(const std::string& path, const std::string& topic,
                                  std::vector<std::string>* warnings) {
  return withBag(path, topic, kImu, [&](rosbag::Bag& bag, const std::string&) {
    return imuOfTopic(bag, topic, [&](const std::string& k, const std::string& e) {
      if (warnings) warnings->push_back(k + (e.empty() ? "" : ": " + e));
    });
  });
}

std::vector<StampedPose> readBagPoses(const std::string& path, const std::string& topic) {
  return withBag(path, topic, "", [&](rosbag::Bag& bag, const std::string& type) {
    try {
      return posesOfTopic(bag, topic, type, [](const std::string&, const std::string&) {});
    } catch (const std::runtime_error& e) {
      throw std::runtime_error(path + ": " + e.what());
    }
  });
}

std::vector<BagImage> readBagImages(const std::string& path, const std::string& topic,
                                    size_t max_images) {
  return withBag(path, topic, std::string(kImage) + " or " + kCompressed,
                 [&](rosbag::Bag& bag, const std::string& type) {
                   std::vector<BagImage> out;
                   rosbag::View v(bag, rosbag::TopicQuery(topic));
                   for (const rosbag::MessageInstance& m : v) {
                     if (max_images > 0 && out.size() >= max_images) break;
                     BagImage b;
                     std::string why;
                     bool unsupported = false;
                     why = imageRecordProblem(m, type != kImage);
                     if (!why.empty()) throw std::runtime_error(path + ": " + topic + ": " + why);
                     if (type == kImage) {
                       auto msg = m.instantiate<sensor_msgs::Image>();
                       if (!msg) continue;
                       b.t = toNs(msg->header.stamp);
                       b.encoding = msg->encoding;
                       b.gray = decodeImage(*msg, &why, &unsupported);
                     } else {
                       auto msg = m.instantiate<sensor_msgs::CompressedImage>();
                       if (!msg) continue;
                       b.t = toNs(msg->header.stamp);
                       b.encoding = msg->format;
                       b.gray = decodeCompressed(*msg, &why);
                     }
                     if (b.gray.empty()) throw std::runtime_error(path + ": " + topic + ": " + why);
                     out.push_back(b);
                   }
                   return out;
                 });
}

struct RosbagReader::Impl {
  std::string path, name;
  RosbagReaderOptions opt;
  RigCalibration calib;
  rosbag::Bag bag;
  std::unique_ptr<rosbag::View> cams;
  rosbag::View::iterator it;
  bool it_started = false;
  std::string type0, type1;
  std::vector<ImuSample> imu;
  std::vector<StampedPose> gt;
  std::optional<std::string> gt_file;
  size_t num_frames = 0;
  double imu_rate = 0.0, cam_rate = 0.0;

  struct Pending {
    TimeNs t;
    cv::Mat img;
  };
  std::deque<Pending> queue[2];
  bool have_frame = false;
  StereoFrame frame;
  int frames_out = 0;
  TimeNs last_frame_t = 0;
  size_t next_imu = 0;
  bool imu_started = false;
  bool cams_done = false;
  WarningTally warnings;

  void warn(const std::string& kind, const std::string& example) { warnings.add(kind, example); }

  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error(path + ": " + what);
  }

  void readImu() {
    imu = imuOfTopic(bag, opt.imu_topic,
                     [this](const std::string& k, const std::string& e) { warn(k, e); });
    if (imu.size() < 2) fail(opt.imu_topic + ": fewer than 2 usable IMU messages");
    std::vector<TimeNs> t;
    for (const auto& s : imu) t.push_back(s.t);
    imu_rate = medianRate(t);
  }

  void readGroundTruth(const std::string& type) {
    gt = posesOfTopic(bag, opt.gt_topic, type,
                      [this](const std::string& k, const std::string& e) { warn(k, e); });
    if (gt.empty()) {
      warn(opt.gt_topic + ": no usable ground-truth messages", "");
      return;
    }
    const fs::path f = fs::temp_directory_path() / ("gvio_bag_gt_" + std::to_string(::getpid()) +
                                                    "_" + std::to_string(g_gt_counter++) + ".txt");
    writeTumTrajectory(f.string(), gt, {"ground truth from " + path + " " + opt.gt_topic});
    gt_file = f.string();
  }

  // Decodes the next camera message into its queue; false at the end of the bag.
  bool pull() {
    if (!it_started) {
      it = cams->begin();
      it_started = true;
    }
    if (it == cams->end()) return false;
    const rosbag::MessageInstance& m = *it;
    const int cam = m.getTopic() == opt.cam0_topic ? 0 : 1;
    const std::string& type = cam == 0 ? type0 : type1;
    std::string why;
    bool unsupported = false;
    cv::Mat img;
    TimeNs t = 0;
    why = imageRecordProblem(m, type != kImage);
    if (!why.empty()) {
      // Nothing is deserialized (or allocated) from a record whose lengths do not fit.
    } else if (type == kImage) {
      auto msg = m.instantiate<sensor_msgs::Image>();
      if (msg) {
        t = toNs(msg->header.stamp);
        img = decodeImage(*msg, &why, &unsupported);
      }
    } else {
      auto msg = m.instantiate<sensor_msgs::CompressedImage>();
      if (msg) {
        t = toNs(msg->header.stamp);
        img = decodeCompressed(*msg, &why);
      }
    }
    const std::string topic = m.getTopic();
    if (t == 0) t = toNs(m.getTime());
    ++it;
    if (unsupported) fail(topic + ": " + why);
    if (img.empty()) {
      warn(topic + ": undecodable images, skipped",
           (why.empty() ? "" : why + ", ") + "stamp " + std::to_string(t));
      return true;
    }
    const CameraModel& c = calib.stereo.camera(cam);
    if (img.cols != c.width() || img.rows != c.height()) {
      fail(topic + ": image is " + std::to_string(img.cols) + "x" + std::to_string(img.rows) +
           " but the calibration of cam" + std::to_string(cam) + " is " +
           std::to_string(c.width()) + "x" + std::to_string(c.height()));
    }
    queue[cam].push_back({t, img});
    return true;
  }

  // Forms the next stereo pair into `frame`; false when the cameras are exhausted.
  bool fill() {
    const TimeNs tol = secToNs(opt.stereo_tolerance_s);
    while (true) {
      if (opt.max_frames > 0 && static_cast<size_t>(frames_out) >= opt.max_frames) return false;
      if (!queue[0].empty() && !queue[1].empty()) {
        const TimeNs dt = queue[0].front().t - queue[1].front().t;
        if (std::llabs(dt) <= tol) {
          Pending l = std::move(queue[0].front()), r = std::move(queue[1].front());
          queue[0].pop_front();
          queue[1].pop_front();
          if (frames_out > 0 && l.t <= last_frame_t) {
            warn("stereo frames with a stamp not after the previous one, skipped",
                 std::to_string(l.t));
            continue;
          }
          frame.t = l.t;
          frame.index = frames_out++;
          frame.left = l.img;
          frame.right = r.img;
          last_frame_t = l.t;
          return true;
        }
        const int drop = dt < 0 ? 0 : 1;
        warn((drop == 0 ? opt.cam0_topic : opt.cam1_topic) +
                 ": images without a partner on the other camera within the stereo tolerance, "
                 "skipped",
             std::to_string(queue[drop].front().t));
        queue[drop].pop_front();
        continue;
      }
      bool more;
      try {
        more = pull();
      } catch (const std::runtime_error& e) {
        if (std::string(e.what()).rfind(path, 0) == 0) throw;
        fail(std::string("cannot read a camera message (") + e.what() + "); corrupted bag?");
      }
      if (!more) {
        for (int c = 0; c < 2; ++c) {
          if (!queue[c].empty())
            warn((c == 0 ? opt.cam0_topic : opt.cam1_topic) +
                     ": trailing images without a partner, skipped",
                 std::to_string(queue[c].front().t));
          queue[c].clear();
        }
        return false;
      }
    }
  }
};

RosbagReader::RosbagReader(const std::string& bag_path, const RigCalibration& calib,
                           const RosbagReaderOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& d = *impl_;
  d.path = bag_path;
  d.name = fs::path(bag_path).stem().string();
  if (fs::path(bag_path).has_parent_path()) {
    d.name = fs::path(bag_path).parent_path().filename().string() + "/" + d.name;
  }
  d.opt = options;
  d.calib = calib;
  if (!calib.stereo.valid()) d.fail("no stereo calibration given for the bag");
  openBag(&d.bag, bag_path);
  std::map<std::string, BagTopicInfo> topics;
  try {
    topics = topicsOf(d.bag);
  } catch (const std::exception& e) {
    d.fail(std::string("cannot read the bag's index (") + e.what() + ")");
  }
  const auto need = [&](const std::string& topic, const std::vector<std::string>& types,
                        const std::string& role, const std::string& key) -> std::string {
    auto it = topics.find(topic);
    if (it == topics.end()) {
      d.fail("no topic '" + topic + "' (" + role + ", config key dataset." + key +
             "); the bag has: " + topicList(topics));
    }
    if (std::find(types.begin(), types.end(), it->second.type) == types.end()) {
      std::string want;
      for (const auto& t : types) want += (want.empty() ? "" : " or ") + t;
      d.fail("topic '" + topic + "' is " + it->second.type + ", expected " + want + " (" + role +
             ")");
    }
    if (it->second.messages == 0) d.fail("topic '" + topic + "' has no messages");
    return it->second.type;
  };
  if (options.cam0_topic == options.cam1_topic) d.fail("cam0 and cam1 topics are the same");
  d.type0 = need(options.cam0_topic, {kImage, kCompressed}, "left images", "cam0_topic");
  d.type1 = need(options.cam1_topic, {kImage, kCompressed}, "right images", "cam1_topic");
  need(options.imu_topic, {kImu}, "IMU", "imu_topic");
  try {
    d.readImu();
    if (!options.gt_topic.empty()) {
      auto it = topics.find(options.gt_topic);
      if (it == topics.end()) {
        d.warn("no ground-truth topic '" + options.gt_topic + "' in the bag; no ATE", "");
      } else if (it->second.type != kOdom && it->second.type != kPose &&
                 it->second.type != kTransform) {
        d.warn("ground-truth topic '" + options.gt_topic + "' is " + it->second.type +
                   ", not Odometry/PoseStamped/TransformStamped; ignored",
               "");
      } else {
        d.readGroundTruth(it->second.type);
      }
    }
    // Camera count and rate from the index (record times), without decoding any image.
    rosbag::View v0(d.bag, rosbag::TopicQuery(options.cam0_topic));
    std::vector<TimeNs> t0;
    for (const rosbag::MessageInstance& m : v0) t0.push_back(toNs(m.getTime()));
    d.cam_rate = medianRate(t0);
    d.num_frames = std::min<size_t>(
        t0.size(), rosbag::View(d.bag, rosbag::TopicQuery(options.cam1_topic)).size());
    if (options.max_frames > 0) d.num_frames = std::min(d.num_frames, options.max_frames);
    d.cams = std::make_unique<rosbag::View>(d.bag, rosbag::TopicQuery(std::vector<std::string>{
                                                       options.cam0_topic, options.cam1_topic}));
  } catch (const std::runtime_error& e) {
    if (std::string(e.what()).rfind(bag_path, 0) == 0) throw;
    d.fail(std::string("cannot read the bag (") + e.what() + "); truncated or corrupted?");
  }
  d.calib.imu.rate_hz = d.imu_rate > 0 ? d.imu_rate : d.calib.imu.rate_hz;
  d.calib.stereo = StereoCalibration(d.calib.stereo.cameraPtr(0), d.calib.stereo.cameraPtr(1),
                                     d.calib.stereo.T_b_c(0), d.calib.stereo.T_b_c(1),
                                     d.cam_rate > 0 ? d.cam_rate : d.calib.stereo.rate_hz());
}

RosbagReader::~RosbagReader() {
  if (impl_ && impl_->gt_file) {
    std::error_code ec;
    fs::remove(*impl_->gt_file, ec);
  }
}

bool RosbagReader::next(DatasetEvent* event) {
  Impl& d = *impl_;
  if (!d.have_frame && !d.cams_done) {
    d.have_frame = d.fill();
    d.cams_done = !d.have_frame;
    if (d.have_frame && !d.imu_started) {
      // Start at the last IMU sample at or before the first frame.
      auto first = std::upper_bound(d.imu.begin(), d.imu.end(), d.frame.t,
                                    [](TimeNs t, const ImuSample& s) { return t < s.t; });
      if (first != d.imu.begin()) --first;
      d.next_imu = static_cast<size_t>(first - d.imu.begin());
      d.imu_started = true;
    }
  }
  if (!d.imu_started) return false;  // no frame at all
  if (d.next_imu < d.imu.size()) {
    const ImuSample& s = d.imu[d.next_imu];
    // After the last frame: one more sample closes the last interval.
    const bool wanted = d.have_frame
                            ? s.t <= d.frame.t
                            : (d.next_imu == 0 || d.imu[d.next_imu - 1].t <= d.last_frame_t);
    if (wanted) {
      event->type = DatasetEvent::Type::kImu;
      event->imu = s;
      ++d.next_imu;
      return true;
    }
  }
  if (!d.have_frame) return false;
  event->type = DatasetEvent::Type::kFrame;
  event->frame = std::move(d.frame);
  d.frame = StereoFrame{};
  d.have_frame = false;
  return true;
}

const RigCalibration& RosbagReader::calibration() const { return impl_->calib; }
size_t RosbagReader::numFrames() const { return impl_->num_frames; }
std::optional<std::string> RosbagReader::groundTruthPath() const { return impl_->gt_file; }
std::string RosbagReader::name() const { return impl_->name; }
const std::vector<StampedPose>& RosbagReader::groundTruth() const { return impl_->gt; }
size_t RosbagReader::numImuSamples() const { return impl_->imu.size(); }
double RosbagReader::imuRateHz() const { return impl_->imu_rate; }
double RosbagReader::cameraRateHz() const { return impl_->cam_rate; }

std::vector<std::string> RosbagReader::warnings() const { return impl_->warnings.lines(); }

}  // namespace gvio
