#include "gvio/core/install_dir.hpp"

#include <filesystem>

namespace gvio {

std::string installedShareDir() {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return "";
  const fs::path d = exe.parent_path().parent_path() / "share" / "gvio";
  return fs::is_directory(d, ec) ? d.string() : "";
}

}  // namespace gvio
