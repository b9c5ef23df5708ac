#include "gvio/pipeline/prefetch_reader.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>

namespace gvio {
namespace {

// Ten IMU samples, then a frame with a small image whose pixels hold the frame index; throws
// std::runtime_error instead of yielding frame `throw_at` (if >= 0). Counts what it yielded.
class FakeReader : public DatasetReader {
 public:
  FakeReader(int frames, int throw_at = -1) : frames_(frames), throw_at_(throw_at) {}
  bool next(DatasetEvent* ev) override {
    if (frame_ >= frames_) return false;
    if (imu_ < 10) {
      ev->type = DatasetEvent::Type::kImu;
      ev->imu.t = (frame_ * 10 + imu_) * 5'000'000LL;
      ++imu_;
      return true;
    }
    if (frame_ == throw_at_) throw std::runtime_error("frame " + std::to_string(frame_) + ": bad");
    ev->type = DatasetEvent::Type::kFrame;
    ev->frame.t = (frame_ * 10 + 9) * 5'000'000LL;
    ev->frame.index = frame_;
    ev->frame.left = cv::Mat(8, 8, CV_8UC1, cv::Scalar(frame_ % 256));
    ev->frame.right = ev->frame.left.clone();
    imu_ = 0;
    yielded_frames_ = ++frame_;
    return true;
  }
  const RigCalibration& calibration() const override { return rig_; }
  size_t numFrames() const override { return static_cast<size_t>(frames_); }
  std::optional<std::string> groundTruthPath() const override { return std::nullopt; }
  std::vector<std::string> warnings() const override { return {"fake warning"}; }
  std::string name() const override { return "fake"; }
  int yieldedFrames() const { return yielded_frames_; }

 private:
  RigCalibration rig_;
  int frames_, throw_at_;
  int frame_ = 0, imu_ = 0;
  std::atomic<int> yielded_frames_{0};
};

TEST(PrefetchReader, YieldsTheInnerReadersEventsInOrder) {
  FakeReader direct(40), inner(40);
  PrefetchReader pre(inner, 3);
  EXPECT_EQ(pre.numFrames(), 40u);
  EXPECT_EQ(pre.name(), "fake");
  DatasetEvent a, b;
  size_t n = 0;
  while (direct.next(&a)) {
    ASSERT_TRUE(pre.next(&b)) << "event " << n;
    ASSERT_EQ(static_cast<int>(a.type), static_cast<int>(b.type));
    if (a.type == DatasetEvent::Type::kImu) {
      EXPECT_EQ(a.imu.t, b.imu.t);
    } else {
      EXPECT_EQ(a.frame.t, b.frame.t);
      EXPECT_EQ(a.frame.index, b.frame.index);
      EXPECT_EQ(cv::norm(a.frame.left, b.frame.left, cv::NORM_INF), 0.0);
    }
    ++n;
  }
  EXPECT_EQ(n, 40u * 11);
  EXPECT_FALSE(pre.next(&b));
  EXPECT_FALSE(pre.next(&b));  // stays at the end
  // The reading thread has finished: the inner reader's warnings come through.
  ASSERT_EQ(pre.warnings().size(), 1u);
}

TEST(PrefetchReader, ReadsBoundedAheadAndStopsWhenDestroyedEarly) {
  FakeReader inner(1000);
  {
    PrefetchReader pre(inner, 4);
    DatasetEvent ev;
    int frames = 0;
    while (frames < 3 && pre.next(&ev)) frames += ev.type == DatasetEvent::Type::kFrame;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));  // let it read all it may
    // 3 consumed, 4 queued, 1 in the reading thread's hands.
    EXPECT_LE(inner.yieldedFrames(), 3 + 4 + 1);
    EXPECT_GE(inner.yieldedFrames(), 3 + 4);
    EXPECT_TRUE(pre.warnings().empty());  // still reading: the inner reader is busy
  }  // joins without reading the remaining frames
  EXPECT_LT(inner.yieldedFrames(), 20);
  EXPECT_THROW(PrefetchReader(inner, 0), std::invalid_argument);
}

TEST(PrefetchReader, RethrowsTheInnerReadersErrorWhereItHappened) {
  FakeReader inner(30, /*throw_at=*/7);
  PrefetchReader pre(inner, 2);
  DatasetEvent ev;
  int frames = 0, imu = 0;
  try {
    while (pre.next(&ev)) (ev.type == DatasetEvent::Type::kFrame ? frames : imu)++;
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "frame 7: bad");
  }
  EXPECT_EQ(frames, 7);           // frames 0 ... 6
  EXPECT_EQ(imu, 8 * 10);         // and the IMU samples before frame 7
  EXPECT_FALSE(pre.next(&ev));    // then the end
}

}  // namespace
}  // namespace gvio
