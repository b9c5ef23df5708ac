#include "gvio/learned/npy.hpp"

#include <cctype>
#include <cstdint>
#include <fstream>
#include <limits>

namespace gvio {

namespace {

// Where the value of 'key' starts in the header dict ({'descr': '<f4', ...}), spaces skipped;
// npos when the key or its ':' is missing.
size_t valueOf(const std::string& h, const std::string& key) {
  const size_t k = h.find("'" + key + "'");
  if (k == std::string::npos) return std::string::npos;
  size_t i = k + key.size() + 2;
  auto skip = [&] {
    while (i < h.size() && std::isspace(static_cast<unsigned char>(h[i]))) ++i;
  };
  skip();
  if (i >= h.size() || h[i] != ':') return std::string::npos;
  ++i;
  skip();
  return i < h.size() ? i : std::string::npos;
}

}  // namespace

int64_t NpyArray::numel() const {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  return n;
}

NpyArray readNpy(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw NpyError("npy " + path + ": cannot open the file");
  std::vector<uint8_t> all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto bad = [&](const std::string& m) { return NpyError("npy " + path + ": " + m); };
  if (all.size() < 10 || all[0] != 0x93 || std::string(all.begin() + 1, all.begin() + 6) != "NUMPY")
    throw bad("not a .npy file (magic missing)");
  const int major = all[6];
  size_t hlen, hstart;
  if (major == 1) {
    hlen = all[8] | (size_t(all[9]) << 8);
    hstart = 10;
  } else if (major == 2 || major == 3) {
    if (all.size() < 12) throw bad("truncated header");
    hlen = all[8] | (size_t(all[9]) << 8) | (size_t(all[10]) << 16) | (size_t(all[11]) << 24);
    hstart = 12;
  } else {
    throw bad("unsupported format version " + std::to_string(major));
  }
  if (hstart + hlen > all.size()) throw bad("truncated header");
  const std::string header(all.begin() + static_cast<long>(hstart),
                           all.begin() + static_cast<long>(hstart + hlen));
  NpyArray a;
  const size_t d = valueOf(header, "descr");
  const size_t d_end = d == std::string::npos ? d : header.find('\'', d + 1);
  if (d == std::string::npos || header[d] != '\'' || d_end == std::string::npos || d_end == d + 1)
    throw bad("no descr");
  a.descr = header.substr(d + 1, d_end - d - 1);
  if (a.descr != "<f4" && a.descr != "|u1")
    throw bad("dtype " + a.descr + " not supported (<f4, |u1)");
  const size_t f = valueOf(header, "fortran_order");
  if (f != std::string::npos && header.compare(f, 4, "True") == 0)
    throw bad("Fortran order not supported");
  const size_t s = valueOf(header, "shape");
  const size_t s_end = s == std::string::npos ? s : header.find(')', s);
  if (s == std::string::npos || header[s] != '(' || s_end == std::string::npos)
    throw bad("no shape");
  // Every run of digits is a dimension; the element count must fit the file (checked below)
  // and never overflow on the way.
  const size_t esize = a.descr == "<f4" ? 4 : 1;
  const size_t dstart = hstart + hlen;
  const uint64_t max_numel = (all.size() - dstart) / esize;
  uint64_t numel = 1;
  for (size_t i = s + 1; i < s_end;) {
    if (!std::isdigit(static_cast<unsigned char>(header[i]))) {
      ++i;
      continue;
    }
    uint64_t v = 0;
    for (; i < s_end && std::isdigit(static_cast<unsigned char>(header[i])); ++i) {
      v = v * 10 + static_cast<uint64_t>(header[i] - '0');
      if (v > static_cast<uint64_t>(std::numeric_limits<int64_t>::max() / 10))
        throw bad("shape dimension too large");
    }
    a.shape.push_back(static_cast<int64_t>(v));
    // numel <= max_numel + 1 throughout, so numel * v cannot overflow when it is <= max_numel.
    numel = v != 0 && numel > max_numel / v ? max_numel + 1 : numel * v;
  }
  if (numel > max_numel)
    throw bad("data holds " + std::to_string(all.size() - dstart) +
              " bytes, less than the shape needs (" + std::to_string(esize) + " bytes each)");
  const size_t need = static_cast<size_t>(numel) * esize;
  a.bytes.assign(all.begin() + static_cast<long>(dstart),
                 all.begin() + static_cast<long>(dstart + need));
  return a;
}

void writeNpyF32(const std::string& path, const std::vector<int64_t>& shape, const float* data) {
  std::string dims;
  int64_t n = 1;
  for (size_t i = 0; i < shape.size(); ++i) {
    dims += (i ? ", " : "") + std::to_string(shape[i]);
    n *= shape[i];
  }
  if (shape.size() == 1) dims += ",";
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (" + dims + "), }";
  // Pad so that magic(6)+version(2)+len(2)+header is a multiple of 64, ending in '\n'.
  const size_t total = 10 + header.size() + 1;
  header.append((64 - total % 64) % 64, ' ');
  header.push_back('\n');
  std::ofstream out(path, std::ios::binary);
  if (!out) throw NpyError("npy " + path + ": cannot create the file");
  const char magic[8] = {'\x93', 'N', 'U', 'M', 'P', 'Y', 1, 0};
  out.write(magic, 8);
  const uint16_t hl = static_cast<uint16_t>(header.size());
  const char len[2] = {static_cast<char>(hl & 0xff), static_cast<char>(hl >> 8)};
  out.write(len, 2);
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(n * 4));
  if (!out) throw NpyError("npy " + path + ": write error");
}

}  // namespace gvio
