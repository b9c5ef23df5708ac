#pragma once
// Every output file gvio writes (trajectory.txt, report.json, config.yaml, eval.json, the SVG
// plot, map.ply, ...) goes through AtomicFile: the bytes go to `PATH.tmp` in the same folder,
// which is flushed to disk and then renamed over PATH. A crash, a kill or a full disk never
// leaves a truncated file where a complete one was, and never a file that looks complete; a
// failed write throws std::runtime_error naming PATH and the system's reason (e.g. "No space
// left on device"), so nothing reports "wrote PATH" for a file that was not written.
#include <cstdio>
#include <string>

namespace gvio {

class AtomicFile {
 public:
  // Opens PATH.tmp for writing (binary); throws naming PATH if that is impossible (folder
  // missing or not writable, PATH is a folder).
  explicit AtomicFile(const std::string& path);
  ~AtomicFile();  // not committed: the temporary is removed, PATH is left as it was
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  FILE* get() { return f_; }
  void write(const std::string& bytes);
  // Flush, fsync, close, rename over PATH. Throws (and removes the temporary) on any error.
  void commit();
  const std::string& path() const { return path_; }

 private:
  [[noreturn]] void fail(const std::string& what, int err);
  std::string path_, tmp_;
  FILE* f_ = nullptr;
};

// The whole file at once.
void writeFileAtomic(const std::string& path, const std::string& bytes);

// Throws naming `dir` unless it is (or can be created as) a writable folder: a run checks its
// --out folder before it starts, not after minutes of work. Creates the folder.
void ensureWritableDir(const std::string& dir, const std::string& what = "output folder");

}  // namespace gvio
