#include "gvio/learned/safetensors.hpp"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>

namespace gvio {
namespace {

[[noreturn]] void fail(const std::string& what, const std::string& msg) {
  throw SafetensorsError("safetensors " + what + ": " + msg);
}

float halfToFloat(uint16_t h) {
  const uint32_t sign = (h >> 15) & 1u, exp = (h >> 10) & 0x1fu, mant = h & 0x3ffu;
  uint32_t f;
  if (exp == 0) {
    if (mant == 0) {
      f = sign << 31;
    } else {  // subnormal
      int e = -1;
      uint32_t m = mant;
      do {
        ++e;
        m <<= 1;
      } while ((m & 0x400u) == 0);
      f = (sign << 31) | (uint32_t(127 - 15 - e) << 23) | ((m & 0x3ffu) << 13);
    }
  } else if (exp == 31) {
    f = (sign << 31) | 0x7f800000u | (mant << 13);
  } else {
    f = (sign << 31) | ((exp + 127 - 15) << 23) | (mant << 13);
  }
  float out;
  std::memcpy(&out, &f, 4);
  return out;
}

}  // namespace

StDtype parseStDtype(const std::string& s) {
  static const std::map<std::string, StDtype> m = {
      {"F64", StDtype::kF64}, {"F32", StDtype::kF32}, {"F16", StDtype::kF16},
      {"BF16", StDtype::kBF16}, {"I64", StDtype::kI64}, {"I32", StDtype::kI32},
      {"I16", StDtype::kI16}, {"I8", StDtype::kI8}, {"U8", StDtype::kU8},
      {"BOOL", StDtype::kBool}};
  auto it = m.find(s);
  if (it == m.end()) throw SafetensorsError("unknown safetensors dtype '" + s + "'");
  return it->second;
}

const char* stDtypeName(StDtype d) {
  switch (d) {
    case StDtype::kF64: return "F64";
    case StDtype::kF32: return "F32";
    case StDtype::kF16: return "F16";
    case StDtype::kBF16: return "BF16";
    case StDtype::kI64: return "I64";
    case StDtype::kI32: return "I32";
    case StDtype::kI16: return "I16";
    case StDtype::kI8: return "I8";
    case StDtype::kU8: return "U8";
    case StDtype::kBool: return "BOOL";
  }
  return "?";
}

size_t stDtypeSize(StDtype d) {
  switch (d) {
    case StDtype::kF64: case StDtype::kI64: return 8;
    case StDtype::kF32: case StDtype::kI32: return 4;
    case StDtype::kF16: case StDtype::kBF16: case StDtype::kI16: return 2;
    default: return 1;
  }
}

int64_t StEntry::numel() const {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  return n;
}

SafetensorsFile SafetensorsFile::read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, "cannot open the file");
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  in.seekg(0);
  std::vector<uint8_t> bytes(static_cast<size_t>(std::max<std::streamoff>(size, 0)));
  if (size > 0 && !in.read(reinterpret_cast<char*>(bytes.data()), size))
    fail(path, "read error");
  return parse(std::move(bytes), path);
}

SafetensorsFile SafetensorsFile::parse(std::vector<uint8_t> bytes, const std::string& what) {
  SafetensorsFile f;
  f.what_ = what;
  if (bytes.size() < 8)
    fail(what, "file of " + std::to_string(bytes.size()) + " bytes is shorter than the 8-byte header length");
  uint64_t n = 0;
  for (int i = 7; i >= 0; --i) n = (n << 8) | bytes[static_cast<size_t>(i)];
  if (n > bytes.size() - 8)
    fail(what, "header length " + std::to_string(n) + " exceeds the file size " +
                   std::to_string(bytes.size()) + " (truncated or not a safetensors file)");
  nlohmann::json header;
  try {
    header = nlohmann::json::parse(bytes.begin() + 8, bytes.begin() + 8 + static_cast<long>(n));
  } catch (const std::exception& e) {
    fail(what, std::string("header is not valid JSON: ") + e.what());
  }
  if (!header.is_object()) fail(what, "header is not a JSON object");
  f.data_start_ = 8 + n;
  const uint64_t data_size = bytes.size() - f.data_start_;
  std::vector<std::pair<uint64_t, uint64_t>> ranges;
  for (auto it = header.begin(); it != header.end(); ++it) {
    const std::string& name = it.key();
    const nlohmann::json& v = it.value();
    if (name == "__metadata__") {
      if (!v.is_object()) fail(what, "__metadata__ is not an object");
      for (auto m = v.begin(); m != v.end(); ++m) {
        if (!m.value().is_string()) fail(what, "__metadata__ value of '" + m.key() + "' is not a string");
        f.metadata_[m.key()] = m.value().get<std::string>();
      }
      continue;
    }
    const std::string where = "tensor '" + name + "'";
    if (!v.is_object() || !v.contains("dtype") || !v.contains("shape") || !v.contains("data_offsets"))
      fail(what, where + " lacks dtype, shape or data_offsets");
    StEntry e;
    try {
      e.dtype = parseStDtype(v.at("dtype").get<std::string>());
      for (const auto& d : v.at("shape")) {
        const int64_t s = d.get<int64_t>();
        if (s < 0) fail(what, where + " has a negative dimension");
        e.shape.push_back(s);
      }
      const auto& off = v.at("data_offsets");
      if (!off.is_array() || off.size() != 2) fail(what, where + ": data_offsets is not [begin, end]");
      e.begin = off[0].get<uint64_t>();
      e.end = off[1].get<uint64_t>();
    } catch (const SafetensorsError& ex) {
      fail(what, where + ": " + ex.what());
    } catch (const nlohmann::json::exception& ex) {
      fail(what, where + ": " + ex.what());
    }
    if (e.begin > e.end || e.end > data_size)
      fail(what, where + " data_offsets [" + std::to_string(e.begin) + ", " + std::to_string(e.end) +
                     "] lie outside the data block of " + std::to_string(data_size) +
                     " bytes (truncated file?)");
    const uint64_t expect = static_cast<uint64_t>(e.numel()) * stDtypeSize(e.dtype);
    if (e.end - e.begin != expect)
      fail(what, where + " holds " + std::to_string(e.end - e.begin) + " bytes, its dtype " +
                     stDtypeName(e.dtype) + " and shape need " + std::to_string(expect));
    if (e.end > e.begin) ranges.emplace_back(e.begin, e.end);
    f.entries_[name] = e;
  }
  std::sort(ranges.begin(), ranges.end());
  for (size_t i = 1; i < ranges.size(); ++i)
    if (ranges[i].first < ranges[i - 1].second) fail(what, "two tensors overlap in the data block");
  f.bytes_ = std::move(bytes);
  return f;
}

const StEntry& SafetensorsFile::entry(const std::string& name) const {
  auto it = entries_.find(name);
  if (it == entries_.end()) fail(what_, "no tensor named '" + name + "'");
  return it->second;
}

std::vector<float> SafetensorsFile::floats(const std::string& name) const {
  const StEntry& e = entry(name);
  const uint8_t* p = data(e);
  const size_t n = static_cast<size_t>(e.numel());
  std::vector<float> out(n);
  switch (e.dtype) {
    case StDtype::kF32:
      std::memcpy(out.data(), p, n * 4);
      break;
    case StDtype::kF64:
      for (size_t i = 0; i < n; ++i) {
        double d;
        std::memcpy(&d, p + 8 * i, 8);
        out[i] = static_cast<float>(d);
      }
      break;
    case StDtype::kF16:
      for (size_t i = 0; i < n; ++i) {
        uint16_t h;
        std::memcpy(&h, p + 2 * i, 2);
        out[i] = halfToFloat(h);
      }
      break;
    case StDtype::kBF16:
      for (size_t i = 0; i < n; ++i) {
        uint16_t h;
        std::memcpy(&h, p + 2 * i, 2);
        const uint32_t u = uint32_t(h) << 16;
        std::memcpy(&out[i], &u, 4);
      }
      break;
    default:
      fail(what_, "tensor '" + name + "' has dtype " + stDtypeName(e.dtype) + ", expected a float type");
  }
  return out;
}

std::vector<uint8_t> writeSafetensors(const std::vector<StWriteTensor>& tensors,
                                      const std::map<std::string, std::string>& metadata) {
  nlohmann::json h = nlohmann::json::object();
  uint64_t off = 0;
  for (const auto& t : tensors) {
    h[t.name] = {{"dtype", stDtypeName(t.dtype)}, {"shape", t.shape},
                 {"data_offsets", {off, off + t.bytes.size()}}};
    off += t.bytes.size();
  }
  if (!metadata.empty()) h["__metadata__"] = metadata;
  std::string js = h.dump();
  while (js.size() % 8) js.push_back(' ');
  const uint64_t n = js.size();
  std::vector<uint8_t> out(8 + n + off);
  for (int i = 0; i < 8; ++i) out[static_cast<size_t>(i)] = static_cast<uint8_t>(n >> (8 * i));
  std::memcpy(out.data() + 8, js.data(), n);
  size_t pos = 8 + n;
  for (const auto& t : tensors) {
    if (!t.bytes.empty()) std::memcpy(out.data() + pos, t.bytes.data(), t.bytes.size());
    pos += t.bytes.size();
  }
  return out;
}

}  // namespace gvio
