#include "gvio/core/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace gvio {

AtomicFile::AtomicFile(const std::string& path) : path_(path), tmp_(path + ".tmp") {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw std::runtime_error(path + ": cannot write: it is a folder");
  f_ = std::fopen(tmp_.c_str(), "wb");
  if (!f_) throw std::runtime_error(path + ": cannot open for writing: " + std::strerror(errno));
}

AtomicFile::~AtomicFile() {
  if (f_) {
    std::fclose(f_);
    std::remove(tmp_.c_str());
  }
}

void AtomicFile::fail(const std::string& what, int err) {
  if (f_) std::fclose(f_);
  f_ = nullptr;
  std::remove(tmp_.c_str());
  throw std::runtime_error(path_ + ": " + what + ": " + std::strerror(err));
}

void AtomicFile::write(const std::string& bytes) {
  if (!f_) throw std::logic_error(path_ + ": write after commit");
  if (!bytes.empty() && std::fwrite(bytes.data(), 1, bytes.size(), f_) != bytes.size())
    fail("write failed", errno);
}

void AtomicFile::commit() {
  if (!f_) throw std::logic_error(path_ + ": committed twice");
  if (std::ferror(f_)) fail("write failed", errno ? errno : EIO);
  if (std::fflush(f_) != 0) fail("write failed", errno);
  if (::fsync(fileno(f_)) != 0 && errno != EINVAL) fail("write failed (fsync)", errno);
  FILE* f = f_;
  f_ = nullptr;
  if (std::fclose(f) != 0) {
    const int err = errno;
    std::remove(tmp_.c_str());
    throw std::runtime_error(path_ + ": write failed: " + std::strerror(err));
  }
  if (std::rename(tmp_.c_str(), path_.c_str()) != 0) {
    const int err = errno;
    std::remove(tmp_.c_str());
    throw std::runtime_error(path_ + ": cannot rename " + tmp_ + " over it: " + std::strerror(err));
  }
}

void writeFileAtomic(const std::string& path, const std::string& bytes) {
  AtomicFile f(path);
  f.write(bytes);
  f.commit();
}

void ensureWritableDir(const std::string& dir, const std::string& what) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw std::runtime_error(dir + ": " + what + " names an existing file, not a folder");
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error(dir + ": cannot create the " + what + ": " + ec.message());
  // Permission bits say little (root, ACLs, read-only mounts): try to create a file.
  const std::string probe = (fs::path(dir) / ".gvio_write_test").string();
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0)
    throw std::runtime_error(dir + ": " + what + " is not writable: " + std::strerror(errno));
  ::close(fd);
  ::unlink(probe.c_str());
}

}  // namespace gvio
