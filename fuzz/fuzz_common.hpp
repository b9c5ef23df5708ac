#pragma once
// Shared by the fuzz targets (fuzz/README.md): every target is a libFuzzer entry point,
// LLVMFuzzerTestOneInput, that writes the input where the parser expects a file and calls the
// parser the way gvio does. A parser may reject an input only by throwing std::exception (the
// target catches it); a crash, a sanitizer report, a hang or an allocation beyond libFuzzer's
// -rss_limit_mb is a bug.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace gvio::fuzz {

// A scratch folder of this process (on tmpfs when there is one), removed at exit.
inline const std::string& scratchDir() {
  static const std::string dir = [] {
    namespace fs = std::filesystem;
    const fs::path base = fs::is_directory("/dev/shm") ? fs::path("/dev/shm") : fs::temp_directory_path();
    const fs::path d = base / ("gvio-fuzz-" + std::to_string(::getpid()));
    fs::create_directories(d);
    static const std::string keep = d.string();
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(keep, ec);
    });
    return d.string();
  }();
  return dir;
}

inline void writeBytes(const std::string& path, const void* data, size_t size) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
}

// Writes the input as scratchDir()/name and returns the path.
inline std::string writeInput(const uint8_t* data, size_t size, const std::string& name) {
  const std::string p = scratchDir() + "/" + name;
  writeBytes(p, data, size);
  return p;
}

// The input split at lines "----" into at most n parts (the last takes the rest); missing
// parts are empty. Lets one input carry several files (data.csv of cam0, cam1, imu0).
inline std::vector<std::string> splitParts(const uint8_t* data, size_t size, size_t n) {
  std::vector<std::string> parts(n);
  const std::string s(reinterpret_cast<const char*>(data), size);
  const std::string sep = "\n----\n";
  size_t pos = 0;
  for (size_t i = 0; i < n; ++i) {
    const size_t next = i + 1 < n ? s.find(sep, pos) : std::string::npos;
    if (next == std::string::npos) {
      parts[i] = s.substr(pos);
      break;
    }
    parts[i] = s.substr(pos, next - pos);
    pos = next + sep.size();
  }
  return parts;
}

}  // namespace gvio::fuzz
