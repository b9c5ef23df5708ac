#include "gvio/mapping/gaussian_ply.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "gvio/core/atomic_file.hpp"

namespace gvio {
namespace {

static_assert(sizeof(float) == 4, "PLY floats are 32-bit");

bool hostIsLittleEndian() {
  const uint16_t one = 1;
  uint8_t b;
  std::memcpy(&b, &one, 1);
  return b == 1;
}

std::vector<std::string> propertyNames() {
  std::vector<std::string> n = {"x", "y", "z", "nx", "ny", "nz", "f_dc_0", "f_dc_1", "f_dc_2"};
  for (int i = 0; i < kPlyRestCoeffs; ++i) n.push_back("f_rest_" + std::to_string(i));
  for (const char* s :
       {"opacity", "scale_0", "scale_1", "scale_2", "rot_0", "rot_1", "rot_2", "rot_3"})
    n.push_back(s);
  return n;
}

int typeSize(const std::string& t) {
  if (t == "float" || t == "float32" || t == "int" || t == "int32" || t == "uint" || t == "uint32")
    return 4;
  if (t == "double" || t == "float64") return 8;
  if (t == "uchar" || t == "uint8" || t == "char" || t == "int8") return 1;
  if (t == "short" || t == "int16" || t == "ushort" || t == "uint16") return 2;
  return 0;
}

// The vertex properties of a PLY header (name -> byte offset and type in a vertex record).
struct PlyProp {
  size_t offset;
  std::string type;
};
struct PlyHeader {
  size_t count = 0;   // vertices
  size_t stride = 0;  // bytes per vertex
  std::map<std::string, PlyProp> props;
};

// Reads the header up to end_header, checking the format and the required float properties.
PlyHeader readPlyHeader(std::istream& in, const std::string& path) {
  std::string line;
  if (!std::getline(in, line) || line != "ply") throw std::runtime_error(path + ": not a PLY file");
  PlyHeader h;
  bool in_vertex = false, have_vertex = false, binary_le = false;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    if (word == "end_header") break;
    if (word == "format") {
      std::string fmt;
      ls >> fmt;
      binary_le = fmt == "binary_little_endian";
    } else if (word == "element") {
      std::string name;
      ls >> name;
      if (have_vertex && !in_vertex) continue;
      in_vertex = name == "vertex";
      if (in_vertex) {
        if (!(ls >> h.count)) throw std::runtime_error(path + ": bad vertex count: " + line);
        have_vertex = true;
      } else if (have_vertex) {
        in_vertex = false;  // elements after the vertices are not read
      } else {
        throw std::runtime_error(path + ": element '" + name + "' before the vertices");
      }
    } else if (word == "property" && in_vertex) {
      std::string type, name;
      ls >> type >> name;
      const int size = typeSize(type);
      if (size == 0) throw std::runtime_error(path + ": unsupported vertex property: " + line);
      h.props[name] = {h.stride, type};
      h.stride += size;
    }
  }
  if (!in) throw std::runtime_error(path + ": header without end_header");
  if (!binary_le) throw std::runtime_error(path + ": only binary_little_endian PLY is supported");
  if (!have_vertex) throw std::runtime_error(path + ": no vertex element");
  for (const char* n : {"x", "y", "z", "f_dc_0", "f_dc_1", "f_dc_2", "opacity", "scale_0",
                        "scale_1", "scale_2", "rot_0", "rot_1", "rot_2", "rot_3"}) {
    auto it = h.props.find(n);
    if (it == h.props.end())
      throw std::runtime_error(path + ": missing vertex property '" + n + "'");
    if (it->second.type != "float" && it->second.type != "float32")
      throw std::runtime_error(path + ": vertex property '" + std::string(n) + "' is not float");
  }
  return h;
}

}  // namespace

void writeGaussianPly(const std::string& path, const std::vector<Gaussian>& gaussians) {
  if (!hostIsLittleEndian()) throw std::runtime_error(path + ": big-endian hosts not supported");
  const std::vector<std::string> names = propertyNames();
  {
    AtomicFile file(path);
    std::ostringstream out;
    out << "ply\nformat binary_little_endian 1.0\n";
    out << "comment gvio uncertainty-aware Gaussian map (3DGS layout)\n";
    out << "element vertex " << gaussians.size() << "\n";
    for (const std::string& n : names) out << "property float " << n << "\n";
    out << "end_header\n";
    file.write(out.str());
    std::vector<float> row(names.size(), 0.f);
    for (const Gaussian& g : gaussians) {
      std::fill(row.begin(), row.end(), 0.f);
      for (int i = 0; i < 3; ++i) row[i] = static_cast<float>(g.mean(i));
      for (int i = 0; i < 3; ++i) row[6 + i] = g.f_dc[i];
      size_t k = 9 + kPlyRestCoeffs;
      row[k++] = static_cast<float>(logit(g.opacity));
      for (int i = 0; i < 3; ++i) row[k++] = static_cast<float>(std::log(g.scale(i)));
      const Quat q = g.rotation.normalized();
      row[k++] = static_cast<float>(q.w());
      row[k++] = static_cast<float>(q.x());
      row[k++] = static_cast<float>(q.y());
      row[k++] = static_cast<float>(q.z());
      file.write(
          std::string(reinterpret_cast<const char*>(row.data()), row.size() * sizeof(float)));
    }
    file.commit();
  }
}

std::vector<Gaussian> readGaussianPly(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open");
  const PlyHeader h = readPlyHeader(in, path);
  const size_t count = h.count, stride = h.stride;
  const std::map<std::string, PlyProp>& props = h.props;
  // The header's count is checked against the bytes that follow it before anything is
  // allocated: a header promising 1e9 vertices must not become a bad_alloc.
  const std::streampos data_start = in.tellg();
  in.seekg(0, std::ios::end);
  const std::streamoff available = in.tellg() - data_start;
  in.seekg(data_start);
  if (stride == 0 || count > static_cast<size_t>(available) / stride)
    throw std::runtime_error(path + ": truncated: the header promises " + std::to_string(count) +
                             " vertices of " + std::to_string(stride) + " bytes, but only " +
                             std::to_string(available) + " bytes follow the header");
  std::vector<char> buf(stride);
  auto get = [&](const char* n) {
    float v;
    std::memcpy(&v, buf.data() + props.at(n).offset, 4);
    return static_cast<double>(v);
  };
  std::vector<Gaussian> out;
  out.reserve(count);
  for (size_t i = 0; i < count; ++i) {
    if (!in.read(buf.data(), stride))
      throw std::runtime_error(path + ": truncated: " + std::to_string(i) + " of " +
                               std::to_string(count) + " vertices");
    Gaussian g;
    g.mean = Vec3(get("x"), get("y"), get("z"));
    g.f_dc = {static_cast<float>(get("f_dc_0")), static_cast<float>(get("f_dc_1")),
              static_cast<float>(get("f_dc_2"))};
    g.opacity = sigmoid(get("opacity"));
    g.scale = Vec3(std::exp(get("scale_0")), std::exp(get("scale_1")), std::exp(get("scale_2")));
    Quat q(get("rot_0"), get("rot_1"), get("rot_2"), get("rot_3"));
    if (!(q.norm() > 0.0) || !g.mean.allFinite() || !g.scale.allFinite())
      throw std::runtime_error(path + ": vertex " + std::to_string(i) + " is not finite/valid");
    g.rotation = q.normalized();
    out.push_back(g);
  }
  return out;
}

}  // namespace gvio
