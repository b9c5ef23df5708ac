#pragma once
// Reads a dataset ahead on its own thread: decoding a stereo pair of PNGs costs about as much
// as the whole KLT front-end (zlib + libpng: ~30% of a `gvio run`'s CPU time), and on its
// own thread it runs while the front-end works on the previous frame, in the gaps the two
// pipeline threads leave.
//
// Yields exactly the inner reader's events, in its order; an exception the inner reader
// throws is rethrown by next() at the position where it was thrown. At most `frames_ahead`
// frames (with the IMU samples before each) wait in the queue, and one more in the reading
// thread's hands. The inner reader is used
// only by the reading thread until this object is destroyed (or the end was reached), so ask
// it for warnings() after that.
#include <atomic>
#include <cstddef>
#include <exception>
#include <memory>
#include <thread>
#include <vector>

#include "gvio/io/dataset.hpp"
#include "gvio/pipeline/bounded_queue.hpp"

namespace gvio {

class PrefetchReader : public DatasetReader {
 public:
  PrefetchReader(DatasetReader& inner, size_t frames_ahead);
  ~PrefetchReader() override;  // stops and joins the reading thread
  PrefetchReader(const PrefetchReader&) = delete;
  PrefetchReader& operator=(const PrefetchReader&) = delete;

  bool next(DatasetEvent* event) override;
  const RigCalibration& calibration() const override { return inner_.calibration(); }
  size_t numFrames() const override { return inner_.numFrames(); }
  std::optional<std::string> groundTruthPath() const override { return inner_.groundTruthPath(); }
  // Only once the reading thread has finished (see above); empty before.
  std::vector<std::string> warnings() const override;
  std::string name() const override { return inner_.name(); }

 private:
  // The events up to and including one frame (or the last events before the end), and what
  // ended the read: nothing, the end of the data, or an exception.
  struct Batch {
    std::vector<DatasetEvent> events;
    bool end = false;
    std::exception_ptr error;
  };
  void readLoop();

  DatasetReader& inner_;
  BoundedQueue<Batch> queue_;
  std::thread thread_;
  std::atomic<bool> finished_{false};
  Batch current_;
  size_t pos_ = 0;
  bool done_ = false;
};

}  // namespace gvio
