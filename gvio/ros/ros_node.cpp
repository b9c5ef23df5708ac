// The ROS 1 node behind `gvio ros` (ros_node.hpp, docs/ros.md): roscpp callbacks push into
// the LiveSource, the Runner of `gvio run` consumes it on its own threads, and its per-frame
// callback publishes odometry, tf, path, landmarks and status.
#include "gvio/ros/ros_node.hpp"

#include <diagnostic_msgs/DiagnosticArray.h>
#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/PointCloud2.h>
#include <spdlog/spdlog.h>
#include <tf2_ros/transform_broadcaster.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <map>
#include <mutex>
#include <thread>

#include "gvio/io/ros_messages.hpp"
#include "gvio/ros/imu_propagator.hpp"
#include "gvio/ros/live_source.hpp"
#include "gvio/ros/ros_camera_info.hpp"

namespace gvio {

bool rosNodeSupported() { return true; }

bool rosInit(const std::vector<std::string>& ros_args, const std::string& node_name,
             const std::atomic<bool>* stop) {
  std::vector<std::string> storage = {"gvio"};
  storage.insert(storage.end(), ros_args.begin(), ros_args.end());
  std::vector<char*> argv;
  for (std::string& s : storage) argv.push_back(s.data());
  int argc = static_cast<int>(argv.size());
  ros::init(argc, argv.data(), node_name, ros::init_options::NoSigintHandler);
  // A node waits for its master; say so, and let Ctrl-C end the wait.
  auto last_note = std::chrono::steady_clock::now() - std::chrono::seconds(10);
  while (!ros::master::check()) {
    if (stop && stop->load()) return false;
    if (std::chrono::steady_clock::now() - last_note > std::chrono::seconds(5)) {
      std::fprintf(stderr, "gvio ros: waiting for the ROS master at %s\n",
                   ros::master::getURI().c_str());
      last_note = std::chrono::steady_clock::now();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return true;
}

namespace {

std::string xmlToText(XmlRpc::XmlRpcValue& v) {
  switch (v.getType()) {
    case XmlRpc::XmlRpcValue::TypeBoolean:
      return static_cast<bool>(v) ? "true" : "false";
    case XmlRpc::XmlRpcValue::TypeInt:
      return std::to_string(static_cast<int>(v));
    case XmlRpc::XmlRpcValue::TypeDouble: {
      char buf[32];
      std::snprintf(buf, sizeof(buf), "%.17g", static_cast<double>(v));
      return buf;
    }
    case XmlRpc::XmlRpcValue::TypeString:
      return static_cast<std::string>(v);
    case XmlRpc::XmlRpcValue::TypeArray: {
      std::string out = "[";
      for (int i = 0; i < v.size(); ++i) out += (i ? ", " : "") + xmlToText(v[i]);
      return out + "]";
    }
    default:
      throw std::runtime_error("a parameter of an unsupported type (not a scalar or a list)");
  }
}

}  // namespace

RosParams rosPrivateParams(const std::vector<std::string>& keys) {
  ros::NodeHandle pnh("~");
  RosParams p;
  pnh.getParam("config", p.config);
  pnh.getParam("calibration", p.calibration);
  pnh.getParam("out", p.out);
  for (const std::string& key : keys) {
    std::string name = key;
    std::replace(name.begin(), name.end(), '.', '/');
    XmlRpc::XmlRpcValue v;
    if (!pnh.getParam(name, v)) continue;
    try {
      p.overrides.push_back(key + "=" + xmlToText(v));
    } catch (const std::exception& e) {
      throw std::runtime_error(pnh.resolveName(name) + ": " + e.what());
    }
  }
  std::vector<std::string> sets;
  if (pnh.getParam("set", sets)) p.overrides.insert(p.overrides.end(), sets.begin(), sets.end());
  return p;
}

namespace {

ros::Time rosTime(TimeNs t) {
  ros::Time r;
  r.fromNSec(static_cast<uint64_t>(std::max<TimeNs>(t, 0)));
  return r;
}

// Body-frame linear velocity and angular rate.
void fillTwist(const Vec3& v_b, const Vec3& omega_b, geometry_msgs::Twist* t) {
  t->linear.x = v_b.x();
  t->linear.y = v_b.y();
  t->linear.z = v_b.z();
  t->angular.x = omega_b.x();
  t->angular.y = omega_b.y();
  t->angular.z = omega_b.z();
}

void fillPose(const SE3& T, geometry_msgs::Pose* p) {
  const Quat q = T.so3();
  p->position.x = T.translation().x();
  p->position.y = T.translation().y();
  p->position.z = T.translation().z();
  p->orientation.w = q.w();
  p->orientation.x = q.x();
  p->orientation.y = q.y();
  p->orientation.z = q.z();
}

// Median, 95th percentile and maximum of a set of samples (ms).
nlohmann::json percentiles(std::vector<double> v) {
  if (v.empty()) return nullptr;
  std::sort(v.begin(), v.end());
  const auto at = [&](double q) {
    return v[std::min(v.size() - 1, size_t(q * (v.size() - 1) + 0.5))];
  };
  return {{"median", at(0.5)}, {"p95", at(0.95)}, {"max", v.back()}, {"n", v.size()}};
}

// Logs each kind of input problem at most once per 5 s (the counts are in the report).
class WarnThrottle {
 public:
  void warn(const std::string& topic, const std::string& what) {
    const std::string kind = topic + what.substr(0, what.find(" ("));
    std::lock_guard<std::mutex> lock(mutex_);
    const auto now = std::chrono::steady_clock::now();
    auto it = last_.find(kind);
    if (it != last_.end() && now - it->second < std::chrono::seconds(5)) return;
    last_[kind] = now;
    // On the console through gvio's log (rosconsole's own printing depends on its
    // configuration), and on /rosout for rqt_console.
    spdlog::warn("{}: {}", topic, what);
    ROS_WARN("%s: %s", topic.c_str(), what.c_str());
  }

 private:
  std::mutex mutex_;
  std::map<std::string, std::chrono::steady_clock::time_point> last_;
};

class Node {
 public:
  Node(const SystemConfig& cfg, const RosConfig& rc, const RigCalibration& rig)
      : cfg_(cfg),
        rc_(rc),
        rig_(rig),
        out_(rc.ns),
        source_(rig, sourceOptions(cfg, rc)),
        propagator_(cfg.backend.gravity) {
    odom_pub_ = out_.advertise<nav_msgs::Odometry>("odometry", 100);
    imu_odom_pub_ = out_.advertise<nav_msgs::Odometry>("imu_odometry", 400);
    path_pub_ = out_.advertise<nav_msgs::Path>("path", 2);
    cloud_pub_ = out_.advertise<sensor_msgs::PointCloud2>("landmarks", 2);
    status_pub_ = out_.advertise<diagnostic_msgs::DiagnosticArray>("status", 10);
    path_.header.frame_id = rc.world_frame;
  }

  void subscribe() {
    ros::NodeHandle nh;
    const DatasetConfig& d = cfg_.dataset;
    for (int cam = 0; cam < 2; ++cam) {
      const std::string topic = cam == 0 ? d.cam0_topic : d.cam1_topic;
      subs_.push_back(nh.subscribe<sensor_msgs::Image>(
          topic, rc_.image_queue,
          boost::function<void(const sensor_msgs::ImageConstPtr&)>(
              [this, cam, topic](const sensor_msgs::ImageConstPtr& m) { onImage(cam, topic, *m); }),
          ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay()));
    }
    subs_.push_back(nh.subscribe<sensor_msgs::Imu>(
        d.imu_topic, rc_.imu_queue,
        boost::function<void(const sensor_msgs::ImuConstPtr&)>(
            [this](const sensor_msgs::ImuConstPtr& m) { onImu(*m); }),
        ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay()));
  }

  LiveSource& source() { return source_; }

  void onFrame(const FrameUpdate& u) {
    const auto arrival = source_.takeArrival(u.t);
    const ros::Time stamp = rosTime(u.t);
    if (u.has_pose) {
      publishPose(u, stamp);
      std::lock_guard<std::mutex> lock(prop_mutex_);
      propagator_.resetTo(u.t, u.T_w_b, u.v_w, u.b_g, u.b_a);
    }
    {
      std::lock_guard<std::mutex> lock(stats_mutex_);
      if (arrival && u.has_pose)
        latency_ms_.push_back(
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - *arrival)
                .count());
      const ros::Time now = ros::Time::now();  // 0 under /use_sim_time before a /clock
      if (u.has_pose && !now.isZero()) stamp_latency_ms_.push_back((now - stamp).toSec() * 1e3);
    }
    ++frames_;
    if (rc_.landmarks_every > 0 && frames_ % rc_.landmarks_every == 0) publishLandmarks(u, stamp);
    publishStatus(u, stamp);
  }

  nlohmann::json report() const {
    const LiveSourceStats s = source_.stats();
    const DatasetConfig& d = cfg_.dataset;
    nlohmann::json j;
    j["topics"] = {{"cam0", d.cam0_topic},
                   {"cam1", d.cam1_topic},
                   {"imu", d.imu_topic},
                   {"namespace", rc_.ns}};
    j["images_received"] = {s.images_received[0], s.images_received[1]};
    j["images_rejected"] = {s.images_rejected[0], s.images_rejected[1]};
    j["images_unpaired"] = s.images_unpaired;
    j["frames_paired"] = s.frames_paired;
    j["frames_delivered"] = s.frames_delivered;
    j["frames_dropped"] = s.frames_dropped;
    j["frames_without_imu"] = s.frames_without_imu;
    j["imu_received"] = s.imu_received;
    j["imu_delivered"] = s.imu_delivered;
    j["imu_rejected"] = s.imu_rejected;
    j["time_resets"] = s.time_resets;
    j["odometry_published"] = odom_published_.load();
    j["imu_odometry_published"] = imu_odom_published_.load();
    std::lock_guard<std::mutex> lock(stats_mutex_);
    // From the moment the node had both images of a pair to the odometry's publication.
    j["latency_ms"] = percentiles(latency_ms_);
    // ros::Time::now() - the image stamp: meaningful when both share a clock (a live rig, or
    // `rosbag play --clock` with /use_sim_time); otherwise null.
    nlohmann::json st = percentiles(stamp_latency_ms_);
    const bool same_clock = !stamp_latency_ms_.empty() && st["median"].get<double>() >= 0.0 &&
                            st["median"].get<double>() < 60e3;
    j["latency_from_stamp_ms"] = same_clock ? st : nlohmann::json(nullptr);
    return j;
  }

 private:
  static LiveSourceOptions sourceOptions(const SystemConfig& cfg, const RosConfig& rc) {
    LiveSourceOptions o;
    o.stereo_tolerance_s = cfg.dataset.stereo_tolerance_s;
    o.imu_wait_s = rc.imu_wait_s;
    o.max_pending_frames = static_cast<size_t>(rc.max_pending_frames);
    o.jump_back_s = rc.jump_back_s;
    o.name = "ros:" + cfg.dataset.cam0_topic + "+" + cfg.dataset.cam1_topic + "+" +
             cfg.dataset.imu_topic;
    return o;
  }

  void onImage(int cam, const std::string& topic, const sensor_msgs::Image& m) {
    std::string why;
    bool unsupported = false;
    const cv::Mat gray = ros_msgs::decodeImage(m, &why, &unsupported);
    if (gray.empty()) {
      source_.rejectImage(cam, why);
      throttle_.warn(topic, why + ": image dropped");
      return;
    }
    const std::string bad =
        source_.pushImage(cam, static_cast<TimeNs>(m.header.stamp.toNSec()), gray);
    if (!bad.empty()) throttle_.warn(topic, bad);
  }

  void onImu(const sensor_msgs::Imu& m) {
    ImuSample s;
    ros_msgs::decodeImu(m, &s);  // LiveSource checks the values and the stamp
    const std::string bad = source_.pushImu(s);
    if (!bad.empty()) {
      throttle_.warn(cfg_.dataset.imu_topic, bad);
      return;
    }
    std::lock_guard<std::mutex> lock(prop_mutex_);
    if (!propagator_.addImu(s)) return;
    const PropagatedState& p = propagator_.state();
    nav_msgs::Odometry o;
    o.header.stamp = rosTime(p.t);
    o.header.frame_id = rc_.world_frame;
    o.child_frame_id = rc_.body_frame;
    fillPose(p.T_w_b, &o.pose.pose);
    fillTwist(p.T_w_b.rotation().transpose() * p.v_w, p.omega_b, &o.twist.twist);
    imu_odom_pub_.publish(o);
    ++imu_odom_published_;
  }

  void publishPose(const FrameUpdate& u, const ros::Time& stamp) {
    nav_msgs::Odometry o;
    o.header.stamp = stamp;
    o.header.frame_id = rc_.world_frame;
    o.child_frame_id = rc_.body_frame;
    fillPose(u.T_w_b, &o.pose.pose);
    if (u.has_covariance)
      for (int r = 0; r < 6; ++r)
        for (int c = 0; c < 6; ++c) o.pose.covariance[6 * r + c] = u.covariance(r, c);
    // The frame state has no angular rate (imu_odometry carries the gyro's).
    fillTwist(u.T_w_b.rotation().transpose() * u.v_w, Vec3::Zero(), &o.twist.twist);
    odom_pub_.publish(o);
    ++odom_published_;
    if (rc_.publish_tf) {
      geometry_msgs::TransformStamped tf;
      tf.header = o.header;
      tf.child_frame_id = rc_.body_frame;
      tf.transform.translation.x = o.pose.pose.position.x;
      tf.transform.translation.y = o.pose.pose.position.y;
      tf.transform.translation.z = o.pose.pose.position.z;
      tf.transform.rotation = o.pose.pose.orientation;
      tf_.sendTransform(tf);
    }
    geometry_msgs::PoseStamped ps;
    ps.header = o.header;
    ps.pose = o.pose.pose;
    path_.poses.push_back(ps);
    if (rc_.path_every > 0 && path_.poses.size() % rc_.path_every == 0) {
      path_.header.stamp = stamp;
      path_pub_.publish(path_);
    }
  }

  void publishLandmarks(const FrameUpdate& u, const ros::Time& stamp) {
    sensor_msgs::PointCloud2 c;
    c.header.stamp = stamp;
    c.header.frame_id = rc_.world_frame;
    c.height = 1;
    c.width = static_cast<uint32_t>(u.landmarks.size());
    const char* names[3] = {"x", "y", "z"};
    for (uint32_t i = 0; i < 3; ++i) {
      sensor_msgs::PointField f;
      f.name = names[i];
      f.offset = 4 * i;
      f.datatype = sensor_msgs::PointField::FLOAT32;
      f.count = 1;
      c.fields.push_back(f);
    }
    c.point_step = 12;
    c.row_step = c.point_step * c.width;
    c.is_dense = true;
    c.data.resize(c.row_step);
    for (size_t i = 0; i < u.landmarks.size(); ++i) {
      const float xyz[3] = {float(u.landmarks[i].x()), float(u.landmarks[i].y()),
                            float(u.landmarks[i].z())};
      std::memcpy(&c.data[12 * i], xyz, 12);
    }
    cloud_pub_.publish(c);
  }

  void publishStatus(const FrameUpdate& u, const ros::Time& stamp) {
    diagnostic_msgs::DiagnosticArray a;
    a.header.stamp = stamp;
    diagnostic_msgs::DiagnosticStatus s;
    s.name = "gvio";
    s.hardware_id = rc_.ns;
    s.message = u.status;
    s.level = u.status == "tracking"       ? diagnostic_msgs::DiagnosticStatus::OK
              : u.status == "initializing" ? diagnostic_msgs::DiagnosticStatus::WARN
                                           : diagnostic_msgs::DiagnosticStatus::ERROR;
    const LiveSourceStats st = source_.stats();
    const auto kv = [&](const std::string& k, const std::string& v) {
      diagnostic_msgs::KeyValue x;
      x.key = k;
      x.value = v;
      s.values.push_back(x);
    };
    kv("initialized", u.frames_with_pose > 0 ? "true" : "false");
    kv("frames_processed", std::to_string(u.frames_processed));
    kv("frames_with_pose", std::to_string(u.frames_with_pose));
    kv("frames_dropped", std::to_string(st.frames_dropped));
    kv("restarts", std::to_string(u.failures));
    kv("segments", std::to_string(u.segments));
    kv("features", std::to_string(u.frontend.features));
    kv("frontend_ms", std::to_string(u.frontend.total_ms));
    kv("backend_ms", std::to_string(u.backend_ms));
    {
      std::lock_guard<std::mutex> lock(stats_mutex_);
      if (!latency_ms_.empty()) kv("latency_ms", std::to_string(latency_ms_.back()));
    }
    a.status.push_back(s);
    status_pub_.publish(a);
  }

  const SystemConfig& cfg_;
  RosConfig rc_;
  RigCalibration rig_;
  ros::NodeHandle out_;
  LiveSource source_;
  std::vector<ros::Subscriber> subs_;
  ros::Publisher odom_pub_, imu_odom_pub_, path_pub_, cloud_pub_, status_pub_;
  tf2_ros::TransformBroadcaster tf_;
  nav_msgs::Path path_;  // back-end thread only
  long frames_ = 0;      // back-end thread only
  std::mutex prop_mutex_;
  ImuPropagator propagator_;
  mutable std::mutex stats_mutex_;
  std::vector<double> latency_ms_, stamp_latency_ms_;
  std::atomic<size_t> odom_published_{0}, imu_odom_published_{0};
  WarnThrottle throttle_;
};

}  // namespace

RosSession runRosSession(const SystemConfig& cfg_in, const RosConfig& rc,
                         std::optional<RigCalibration> rig, const ImuCalibration& imu,
                         const std::function<void(Runner&)>& prepare,
                         const std::atomic<bool>* stop) {
  SystemConfig cfg = cfg_in;
  cfg.pipeline.realtime = false;  // the sensor paces the frames
  cfg.pipeline.progress = false;
  ros::AsyncSpinner spinner(2);
  spinner.start();
  if (!rig) {
    rig = rigFromCameraInfoTopics(rc, imu, stop);
    if (!rig) throw std::runtime_error("stopped while waiting for the CameraInfo topics");
  }
  Node node(cfg, rc, *rig);
  Runner runner(cfg, *rig);
  if (prepare) prepare(runner);
  runner.setFrameCallback([&node](const FrameUpdate& u) { node.onFrame(u); },
                          FrameCallbackOptions{rc.covariance, rc.landmarks_every > 0});
  RosSession session;
  std::string error;
  std::atomic<bool> done{false};
  std::thread worker([&] {
    try {
      session.result = runner.run(node.source());
    } catch (const std::exception& e) {
      error = e.what();
    }
    done = true;
  });
  node.subscribe();
  spdlog::info("gvio ros: listening on {}, {} and {}; publishing under {}", cfg.dataset.cam0_topic,
               cfg.dataset.cam1_topic, cfg.dataset.imu_topic, rc.ns);
  while (!done && ros::ok() && !(stop && stop->load()))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  node.source().close();  // what is pending is processed, then the run ends
  worker.join();
  spinner.stop();
  if (!error.empty()) throw std::runtime_error(error);
  session.report = node.report();
  return session;
}

}  // namespace gvio
