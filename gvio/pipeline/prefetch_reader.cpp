#include "gvio/pipeline/prefetch_reader.hpp"

#include <stdexcept>

namespace gvio {

PrefetchReader::PrefetchReader(DatasetReader& inner, size_t frames_ahead)
    : inner_(inner), queue_(frames_ahead) {
  if (frames_ahead == 0) throw std::invalid_argument("PrefetchReader: frames_ahead must be > 0");
  thread_ = std::thread([this] { readLoop(); });
}

PrefetchReader::~PrefetchReader() {
  queue_.close();  // a blocked push returns false and the loop ends
  if (thread_.joinable()) thread_.join();
}

void PrefetchReader::readLoop() {
  Batch b;
  for (;;) {
    DatasetEvent ev;
    bool more = false;
    try {
      more = inner_.next(&ev);
    } catch (...) {
      b.error = std::current_exception();
    }
    if (b.error || !more) {
      b.end = true;
      // Before the push: the consumer that pops the end may ask for warnings() at once, and the
      // inner reader is not touched again (set after the push, a consumer could see the end
      // and still get no warnings; found by the ASan build, whose timing made it happen).
      finished_ = true;
      queue_.push(std::move(b));
      return;
    }
    const bool frame = ev.type == DatasetEvent::Type::kFrame;
    b.events.push_back(std::move(ev));
    if (frame) {
      if (!queue_.push(std::move(b))) break;  // closed: the consumer is gone
      b = Batch();
    }
  }
  finished_ = true;
}

bool PrefetchReader::next(DatasetEvent* event) {
  while (!done_) {
    if (pos_ < current_.events.size()) {
      *event = std::move(current_.events[pos_++]);
      return true;
    }
    if (current_.end) {
      done_ = true;
      if (current_.error) std::rethrow_exception(current_.error);
      break;
    }
    auto b = queue_.pop();
    if (!b) {
      done_ = true;
      break;
    }
    current_ = std::move(*b);
    pos_ = 0;
  }
  return false;
}

std::vector<std::string> PrefetchReader::warnings() const {
  if (!finished_) return {};
  return inner_.warnings();
}

}  // namespace gvio
