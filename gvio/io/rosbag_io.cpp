#include "gvio/io/rosbag_io.hpp"

#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <unistd.h>
#include <console_bridge/console.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <deque>
#include <functional>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <stdexcept>

#include "gvio/io/euroc_reader.hpp"
#include "gvio/io/image_io.hpp"

namespace gvio {

namespace fs = std::filesystem;

bool rosbagSupported() { return true; }

namespace {

constexpr const char* kImage = "sensor_msgs/Image";
constexpr const char* kCompressed = "sensor_msgs/CompressedImage";
constexpr const char* kImu = "sensor_msgs/Imu";
constexpr const char* kOdom = "nav_msgs/Odometry";
constexpr const char* kPose = "geometry_msgs/PoseStamped";
constexpr const char* kTransform = "geometry_msgs/TransformStamped";

TimeNs toNs(const ros::Time& t) { return static_cast<TimeNs>(t.toNSec()); }

ros::Time fromNs(TimeNs t) {
  ros::Time r;
  r.fromNSec(static_cast<uint64_t>(t));
  return r;
}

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
                             std::to_string(size) + " bytes); truncated or corrupted files fail here");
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
      if (fl > h.size() - i - 4) fail(at, "a header field of " + std::to_string(fl) + " bytes runs past its header");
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
    if ((op == kBagHeader || op == kChunkInfo) && ref != UINT64_MAX && !(op == kBagHeader && ref == 0))
      must_start.push_back({pos, ref});
    pos = data_at + 4 + dl;
  }
  for (const auto& [at, ref] : must_start)
    if (!starts.count(ref)) fail(at, "it points to byte " + std::to_string(ref) + ", where no record starts");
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

Quat quatOf(double w, double x, double y, double z) {
  Quat q(w, x, y, z);
  return q.norm() > 1e-9 ? q.normalized() : Quat::Identity();
}

// One decoded image as 8-bit gray, or an empty Mat with *why set.
cv::Mat decodeImage(const sensor_msgs::Image& m, std::string* why, bool* unsupported) {
  std::string enc = m.encoding;
  std::transform(enc.begin(), enc.end(), enc.begin(), ::tolower);
  int type = -1, code = -1;
  if (enc == "mono8" || enc == "8uc1") type = CV_8UC1;
  else if (enc == "mono16" || enc == "16uc1") type = CV_16UC1;
  else if (enc == "bgr8" || enc == "8uc3") type = CV_8UC3;
  else if (enc == "rgb8") type = CV_8UC3, code = cv::COLOR_RGB2GRAY;
  else if (enc == "bgra8" || enc == "8uc4") type = CV_8UC4;
  else if (enc == "rgba8") type = CV_8UC4, code = cv::COLOR_RGBA2GRAY;
  else if (enc == "bgr16") type = CV_16UC3;
  else if (enc == "rgb16") type = CV_16UC3, code = cv::COLOR_RGB2GRAY;
  if (type < 0) {
    *unsupported = true;
    *why = "encoding '" + m.encoding +
           "' is not supported (mono8, mono16, bgr8, rgb8, bgra8, rgba8, bgr16, rgb16, 8UC1/3/4, 16UC1)";
    return cv::Mat();
  }
  const size_t row_bytes = static_cast<size_t>(m.width) * CV_ELEM_SIZE(type);
  if (m.width == 0 || m.height == 0 || m.step < row_bytes ||
      m.data.size() < static_cast<size_t>(m.step) * m.height) {
    *why = "image data does not match its header (" + std::to_string(m.width) + "x" +
           std::to_string(m.height) + " " + m.encoding + ", step " + std::to_string(m.step) +
           ", " + std::to_string(m.data.size()) + " bytes)";
    return cv::Mat();
  }
  cv::Mat view(static_cast<int>(m.height), static_cast<int>(m.width), type,
               const_cast<uint8_t*>(m.data.data()), m.step);
  cv::Mat img = view;
  if (CV_MAT_DEPTH(type) == CV_16U && m.is_bigendian) {
    img = view.clone();
    for (int r = 0; r < img.rows; ++r) {
      uint16_t* p = img.ptr<uint16_t>(r);
      for (int c = 0; c < img.cols * img.channels(); ++c) p[c] = static_cast<uint16_t>((p[c] >> 8) | (p[c] << 8));
    }
  }
  if (code >= 0) {
    // RGB order: toGray8 assumes OpenCV's BGR, so swap first (16-bit data shifted by toGray8).
    cv::Mat bgr;
    cv::cvtColor(img, bgr, img.channels() == 4 ? cv::COLOR_RGBA2BGRA : cv::COLOR_RGB2BGR);
    img = bgr;
  }
  return toGray8(img);  // copies: never a view of the message buffer
}

// Checks a serialized sensor_msgs/Image or CompressedImage record before it is deserialized:
// ROS's deserializer sizes the data vector from the record's own length field, so a corrupt
// field claiming 0x7fffffff bytes would allocate 2 GB before failing. Returns "" when every
// string and array length fits inside the record (and, for Image, data covers step * height).
std::string imageRecordProblem(const rosbag::MessageInstance& m, bool compressed) {
  std::vector<uint8_t> raw(m.size());
  try {
    ros::serialization::OStream out(raw.data(), static_cast<uint32_t>(raw.size()));
    m.write(out);
  } catch (const std::exception& e) {
    return std::string("unreadable record (") + e.what() + ")";
  }
  size_t pos = 0;
  bool ok = true;
  const auto u32 = [&]() -> uint64_t {
    if (pos + 4 > raw.size()) return ok = false, 0;
    uint32_t v;
    std::memcpy(&v, raw.data() + pos, 4);
    pos += 4;
    return v;
  };
  const auto skip = [&](uint64_t n) {
    if (n > raw.size() - std::min(pos, raw.size())) return ok = false, void();
    pos += n;
  };
  u32(), u32(), u32();  // header: seq, stamp
  skip(u32());          // frame_id
  uint64_t height = 0, step = 0;
  if (!compressed) {
    height = u32();
    u32();       // width
    skip(u32());  // encoding
    skip(1);      // is_bigendian
    step = u32();
  } else {
    skip(u32());  // format
  }
  const uint64_t data = u32();
  if (!ok) return "record of " + std::to_string(raw.size()) + " bytes ends inside its header";
  if (data > raw.size() - pos)
    return "data claims " + std::to_string(data) + " bytes but the record holds " +
           std::to_string(raw.size() - pos);
  if (!compressed && data < step * height)
    return "data holds " + std::to_string(data) + " bytes, less than step x height = " +
           std::to_string(step) + " x " + std::to_string(height);
  return "";
}

cv::Mat decodeCompressed(const sensor_msgs::CompressedImage& m, std::string* why) {
  const cv::Mat buf(1, static_cast<int>(m.data.size()), CV_8UC1, const_cast<uint8_t*>(m.data.data()));
  cv::Mat raw;
  try {
    raw = cv::imdecode(buf, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {
  }
  if (raw.empty()) {
    *why = "compressed image (format '" + m.format + "') cannot be decoded";
    return cv::Mat();
  }
  return toGray8(raw);
}

double medianRate(std::vector<TimeNs> t) {
  if (t.size() < 2) return 0.0;
  std::sort(t.begin(), t.end());
  std::vector<TimeNs> d;
  for (size_t i = 1; i < t.size(); ++i)
    if (t[i] > t[i - 1]) d.push_back(t[i] - t[i - 1]);
  if (d.empty()) return 0.0;
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  return 1e9 / static_cast<double>(d[d.size() / 2]);
}

using WarnFn = std::function<void(const std::string&, const std::string&)>;

std::vector<ImuSample> imuOfTopic(rosbag::Bag& bag, const std::string& topic, const WarnFn& warn) {
  std::vector<ImuSample> imu;
  rosbag::View v(bag, rosbag::TopicQuery(topic));
  for (const rosbag::MessageInstance& m : v) {
    auto msg = m.instantiate<sensor_msgs::Imu>();
    if (!msg) continue;
    ImuSample s;
    s.t = toNs(msg->header.stamp);
    if (s.t == 0) {
      warn(topic + ": messages with a zero header stamp (record time used)", "");
      s.t = toNs(m.getTime());
    }
    s.gyro = Vec3(msg->angular_velocity.x, msg->angular_velocity.y, msg->angular_velocity.z);
    s.accel = Vec3(msg->linear_acceleration.x, msg->linear_acceleration.y, msg->linear_acceleration.z);
    if (!s.gyro.allFinite() || !s.accel.allFinite()) {
      warn(topic + ": samples with NaN/inf values, skipped", std::to_string(s.t));
      continue;
    }
    if (!imuPlausible(s.gyro, s.accel)) {
      warn(topic + ": samples with implausible values (|w| > 1000 rad/s or |a| > 10000 m/s^2), skipped",
           std::to_string(s.t));
      continue;
    }
    imu.push_back(s);
  }
  std::stable_sort(imu.begin(), imu.end(), [](const ImuSample& a, const ImuSample& b) { return a.t < b.t; });
  std::vector<ImuSample> unique;
  for (const ImuSample& s : imu) {
    if (!unique.empty() && s.t == unique.back().t) {
      warn(topic + ": samples with a duplicate header stamp, skipped", std::to_string(s.t));
      continue;
    }
    unique.push_back(s);
  }
  return unique;
}

std::vector<StampedPose> posesOfTopic(rosbag::Bag& bag, const std::string& topic,
                                      const std::string& type, const WarnFn& warn) {
  std::vector<StampedPose> gt;
  rosbag::View v(bag, rosbag::TopicQuery(topic));
  for (const rosbag::MessageInstance& m : v) {
    StampedPose p;
    if (type == kOdom) {
      auto o = m.instantiate<nav_msgs::Odometry>();
      if (!o) continue;
      const auto& q = o->pose.pose.orientation;
      const auto& x = o->pose.pose.position;
      p.t = toNs(o->header.stamp);
      p.T_w_b = SE3(quatOf(q.w, q.x, q.y, q.z), Vec3(x.x, x.y, x.z));
    } else if (type == kPose) {
      auto o = m.instantiate<geometry_msgs::PoseStamped>();
      if (!o) continue;
      const auto& q = o->pose.orientation;
      const auto& x = o->pose.position;
      p.t = toNs(o->header.stamp);
      p.T_w_b = SE3(quatOf(q.w, q.x, q.y, q.z), Vec3(x.x, x.y, x.z));
    } else if (type == kTransform) {
      auto o = m.instantiate<geometry_msgs::TransformStamped>();
      if (!o) continue;
      const auto& q = o->transform.rotation;
      const auto& x = o->transform.translation;
      p.t = toNs(o->header.stamp);
      p.T_w_b = SE3(quatOf(q.w, q.x, q.y, q.z), Vec3(x.x, x.y, x.z));
    } else {
      throw std::runtime_error("topic '" + topic + "' is " + type +
                               ", not nav_msgs/Odometry, PoseStamped or TransformStamped");
    }
    if (!p.T_w_b.translation().allFinite()) {
      warn(topic + ": poses with NaN/inf values, skipped", std::to_string(p.t));
      continue;
    }
    if (p.t == 0) p.t = toNs(m.getTime());
    gt.push_back(p);
  }
  std::stable_sort(gt.begin(), gt.end(), [](const StampedPose& a, const StampedPose& b) { return a.t < b.t; });
  gt.erase(std::unique(gt.begin(), gt.end(), [](const StampedPose& a, const StampedPose& b) { return a.t == b.t; }),
           gt.end());
  return gt;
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
      throw std::runtime_error(path + ": no topic '" + topic + "'; the bag has: " + topicList(topics));
    if (!want.empty() && want.find(it->second.type) == std::string::npos)
      throw std::runtime_error(path + ": topic '" + topic + "' is " + it->second.type + ", expected " + want);
    return body(bag, it->second.type);
  } catch (const std::runtime_error& e) {
    if (std::string(e.what()).rfind(path, 0) == 0) throw;
    throw std::runtime_error(path + ": cannot read the bag (" + e.what() + "); truncated or corrupted?");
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

std::vector<BagImage> readBagImages(const std::string& path, const std::string& topic, size_t max_images) {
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
  struct Warning {
    size_t count = 0;
    std::string example;
  };
  std::map<std::string, Warning> warnings;

  void warn(const std::string& kind, const std::string& example) {
    Warning& w = warnings[kind];
    if (w.count++ == 0) w.example = example;
  }

  [[noreturn]] void fail(const std::string& what) const { throw std::runtime_error(path + ": " + what); }

  void readImu() {
    imu = imuOfTopic(bag, opt.imu_topic, [this](const std::string& k, const std::string& e) { warn(k, e); });
    if (imu.size() < 2) fail(opt.imu_topic + ": fewer than 2 usable IMU messages");
    std::vector<TimeNs> t;
    for (const auto& s : imu) t.push_back(s.t);
    imu_rate = medianRate(t);
  }

  void readGroundTruth(const std::string& type) {
    gt = posesOfTopic(bag, opt.gt_topic, type, [this](const std::string& k, const std::string& e) { warn(k, e); });
    if (gt.empty()) {
      warn(opt.gt_topic + ": no usable ground-truth messages", "");
      return;
    }
    const fs::path f = fs::temp_directory_path() /
                       ("gvio_bag_gt_" + std::to_string(::getpid()) + "_" +
                        std::to_string(g_gt_counter++) + ".txt");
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
      warn(topic + ": undecodable images, skipped", (why.empty() ? "" : why + ", ") + "stamp " + std::to_string(t));
      return true;
    }
    const CameraModel& c = calib.stereo.camera(cam);
    if (img.cols != c.width() || img.rows != c.height()) {
      fail(topic + ": image is " + std::to_string(img.cols) + "x" + std::to_string(img.rows) +
           " but the calibration of cam" + std::to_string(cam) + " is " + std::to_string(c.width()) +
           "x" + std::to_string(c.height()));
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
            warn("stereo frames with a stamp not after the previous one, skipped", std::to_string(l.t));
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
                 ": images without a partner on the other camera within the stereo tolerance, skipped",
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
            warn((c == 0 ? opt.cam0_topic : opt.cam1_topic) + ": trailing images without a partner, skipped",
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
      d.fail("topic '" + topic + "' is " + it->second.type + ", expected " + want + " (" + role + ")");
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
      } else if (it->second.type != kOdom && it->second.type != kPose && it->second.type != kTransform) {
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
    d.num_frames = std::min<size_t>(t0.size(), rosbag::View(d.bag, rosbag::TopicQuery(options.cam1_topic)).size());
    if (options.max_frames > 0) d.num_frames = std::min(d.num_frames, options.max_frames);
    d.cams = std::make_unique<rosbag::View>(
        d.bag, rosbag::TopicQuery(std::vector<std::string>{options.cam0_topic, options.cam1_topic}));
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
    const bool wanted = d.have_frame ? s.t <= d.frame.t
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

std::vector<std::string> RosbagReader::warnings() const {
  std::vector<std::string> out;
  for (const auto& [kind, w] : impl_->warnings) {
    out.push_back(kind + (w.count > 1 || !w.example.empty()
                              ? ": " + std::to_string(w.count) +
                                    (w.example.empty() ? "" : " (first: " + w.example + ")")
                              : ""));
  }
  return out;
}

// ------------------------------------------------------------------------------ writing

size_t writeRosbag(const std::string& path, DatasetReader& source,
                   const std::vector<GroundTruthState>& truth, const RosbagWriteOptions& o) {
  rosbag::Bag bag;
  try {
    bag.open(path, rosbag::bagmode::Write);
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": cannot write bag (" + e.what() + ")");
  }
  if (o.compression == "bz2") bag.setCompression(rosbag::compression::BZ2);
  else if (o.compression == "lz4") bag.setCompression(rosbag::compression::LZ4);
  else if (o.compression != "none") throw std::runtime_error("bag compression must be none, bz2 or lz4");
  if (o.image_encoding != "bgr8" && o.image_encoding != "rgb8" && o.image_encoding != "mono8" &&
      o.image_encoding != "mono16")
    throw std::runtime_error("bag image encoding must be bgr8, rgb8, mono8 or mono16");
  const TimeNs delay = secToNs(o.record_delay_s);
  // Ground truth interleaved in time order with the sensor messages.
  size_t next_gt = 0;
  const auto writeGtUpTo = [&](TimeNs t) {
    for (; next_gt < truth.size() && truth[next_gt].t <= t; ++next_gt) {
      const GroundTruthState& s = truth[next_gt];
      nav_msgs::Odometry m;
      m.header.stamp = fromNs(s.t);
      m.header.frame_id = "world";
      m.child_frame_id = "body";
      const Vec3 p = s.T_w_b.translation();
      const Quat q(s.T_w_b.rotation());
      m.pose.pose.position.x = p.x(), m.pose.pose.position.y = p.y(), m.pose.pose.position.z = p.z();
      m.pose.pose.orientation.w = q.w(), m.pose.pose.orientation.x = q.x();
      m.pose.pose.orientation.y = q.y(), m.pose.pose.orientation.z = q.z();
      m.twist.twist.linear.x = s.v_w.x(), m.twist.twist.linear.y = s.v_w.y();
      m.twist.twist.linear.z = s.v_w.z();
      bag.write(o.gt_topic, fromNs(s.t + delay), m);
    }
  };
  size_t frames = 0;
  uint32_t seq_imu = 0, seq_img = 0;
  DatasetEvent ev;
  while (source.next(&ev)) {
    if (ev.type == DatasetEvent::Type::kImu) {
      writeGtUpTo(ev.imu.t);
      sensor_msgs::Imu m;
      m.header.stamp = fromNs(ev.imu.t);
      m.header.seq = seq_imu++;
      m.header.frame_id = "imu";
      m.orientation_covariance[0] = -1;  // no orientation estimate (REP 145)
      m.angular_velocity.x = ev.imu.gyro.x(), m.angular_velocity.y = ev.imu.gyro.y();
      m.angular_velocity.z = ev.imu.gyro.z();
      m.linear_acceleration.x = ev.imu.accel.x(), m.linear_acceleration.y = ev.imu.accel.y();
      m.linear_acceleration.z = ev.imu.accel.z();
      bag.write(o.imu_topic, fromNs(ev.imu.t + delay), m);
      continue;
    }
    writeGtUpTo(ev.frame.t);
    const cv::Mat* imgs[2] = {&ev.frame.left, &ev.frame.right};
    const std::string* topics[2] = {&o.cam0_topic, &o.cam1_topic};
    for (int c = 0; c < 2; ++c) {
      cv::Mat img = *imgs[c];
      if (o.image_encoding == "bgr8" || o.image_encoding == "rgb8") cv::cvtColor(img, img, cv::COLOR_GRAY2BGR);
      if (o.image_encoding == "mono16") img.convertTo(img, CV_16U, 257.0);  // 255 -> 65535
      if (!img.isContinuous()) img = img.clone();
      sensor_msgs::Image m;
      m.header.stamp = fromNs(ev.frame.t);
      m.header.seq = seq_img;
      m.header.frame_id = c == 0 ? "cam0" : "cam1";
      m.height = static_cast<uint32_t>(img.rows);
      m.width = static_cast<uint32_t>(img.cols);
      m.encoding = o.encoding_label.empty() ? o.image_encoding : o.encoding_label;
      m.is_bigendian = 0;
      m.step = static_cast<uint32_t>(img.cols * img.elemSize());
      m.data.assign(img.data, img.data + img.total() * img.elemSize());
      // The right image is recorded a little later, as two camera drivers would.
      bag.write(*topics[c], fromNs(ev.frame.t + delay + c * 1000000), m);
    }
    ++seq_img;
    ++frames;
  }
  writeGtUpTo(std::numeric_limits<TimeNs>::max());
  bag.close();
  return frames;
}

size_t convertToRosbag(const std::string& asl_dir, const std::string& bag_path,
                       const RosbagWriteOptions& options) {
  EurocReader reader(asl_dir);
  std::vector<GroundTruthState> truth;
  if (reader.groundTruthPath()) truth = readEurocGroundTruth(*reader.groundTruthPath());
  const fs::path dir = fs::path(bag_path).parent_path();
  if (!dir.empty()) fs::create_directories(dir);
  writeKalibrCamchain((dir / "camchain.yaml").string(), reader.calibration().stereo);
  writeKalibrImu((dir / "imu.yaml").string(), reader.calibration().imu);
  return writeRosbag(bag_path, reader, truth, options);
}

}  // namespace gvio
