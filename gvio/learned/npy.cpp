#include "gvio/learned/npy.hpp"

#include <fstream>
#include <regex>

namespace gvio {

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
  std::smatch m;
  NpyArray a;
  if (!std::regex_search(header, m, std::regex("'descr'\\s*:\\s*'([^']+)'"))) throw bad("no descr");
  a.descr = m[1];
  if (a.descr != "<f4" && a.descr != "|u1") throw bad("dtype " + a.descr + " not supported (<f4, |u1)");
  if (std::regex_search(header, m, std::regex("'fortran_order'\\s*:\\s*True")))
    throw bad("Fortran order not supported");
  if (!std::regex_search(header, m, std::regex("'shape'\\s*:\\s*\\(([^)]*)\\)"))) throw bad("no shape");
  const std::string dims = m[1];
  static const std::regex kNum("[0-9]+");
  std::sregex_iterator it(dims.begin(), dims.end(), kNum), end;
  for (; it != end; ++it) a.shape.push_back(std::stoll(it->str()));
  const size_t esize = a.descr == "<f4" ? 4 : 1;
  const size_t need = static_cast<size_t>(a.numel()) * esize;
  const size_t dstart = hstart + hlen;
  if (all.size() - dstart < need)
    throw bad("data holds " + std::to_string(all.size() - dstart) + " bytes, shape needs " +
              std::to_string(need));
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
