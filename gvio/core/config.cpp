#include "gvio/core/config.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

namespace gvio {
namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

std::string fmtDouble(double v) {
  std::ostringstream o;
  o.precision(12);
  o << v;
  std::string s = o.str();
  // Keep a decimal point so the YAML reads back as a float.
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

YAML::Node scalarNode(const std::string& text) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(std::string("cannot parse '") + text + "'");
  }
}

void flatten(const YAML::Node& n, const std::string& prefix,
             std::vector<std::pair<std::string, YAML::Node>>* out) {
  if (n.IsMap()) {
    for (const auto& kv : n) {
      const std::string k = kv.first.as<std::string>();
      flatten(kv.second, prefix.empty() ? k : prefix + "." + k, out);
    }
  } else if (!prefix.empty()) {
    out->emplace_back(prefix, n);
  }
}

std::string nodeText(const YAML::Node& n) {
  if (n.IsSequence()) {
    std::string s = "[";
    for (size_t i = 0; i < n.size(); ++i) s += (i ? ", " : "") + n[i].as<std::string>();
    return s + "]";
  }
  if (n.IsNull()) return "";
  return n.as<std::string>();
}

// An int key's range, clipped to what an int holds.
Range intRange(Range r) {
  r.min = std::max(r.min, double(std::numeric_limits<int>::min()));
  r.max = std::min(r.max, double(std::numeric_limits<int>::max()));
  return r;
}

void checkRange(double x, const Range& r, const std::string& text) {
  if (!r.contains(x)) throw std::invalid_argument(text + " is out of range (expected " + r.text() + ")");
}

std::string fmtBound(double v) {
  std::ostringstream o;
  o.precision(12);
  o << v;
  return o.str();
}

}  // namespace

std::string Range::text() const {
  const bool lo = std::isfinite(min), hi = std::isfinite(max);
  if (lo && hi) return std::string(min_open ? "(" : "[") + fmtBound(min) + ", " + fmtBound(max) + "]";
  if (lo) return std::string(min_open ? "> " : ">= ") + fmtBound(min);
  if (hi) return "<= " + fmtBound(max);
  return "any number";
}

void ConfigSchema::addEntry(const std::string& key, Entry e) {
  if (entries_.count(key)) throw std::logic_error("config key bound twice: " + key);
  order_.push_back(key);
  entries_.emplace(key, std::move(e));
}

void ConfigSchema::add(const std::string& key, bool* f, const std::string& doc) {
  addEntry(key, {doc, "bool",
                 [f](const std::string& v) {
                   const std::string t = trim(v);
                   if (t == "true" || t == "1" || t == "on" || t == "yes") *f = true;
                   else if (t == "false" || t == "0" || t == "off" || t == "no") *f = false;
                   else throw std::invalid_argument("expected true or false, got '" + t + "'");
                 },
                 [f] { return std::string(*f ? "true" : "false"); }});
}

void ConfigSchema::add(const std::string& key, int* f, const std::string& doc, Range range) {
  const Range r = intRange(range);
  Entry e{doc, "int",
          [f, r](const std::string& v) {
            const std::string t = trim(v);
            size_t pos = 0;
            long long x = 0;
            try {
              x = std::stoll(t, &pos);
            } catch (const std::out_of_range&) {
              throw std::invalid_argument(t + " is out of range (expected " + r.text() + ")");
            } catch (...) {
              pos = 0;
            }
            if (t.empty() || pos != t.size())
              throw std::invalid_argument("expected an integer, got '" + t + "'");
            checkRange(static_cast<double>(x), r, t);
            *f = static_cast<int>(x);
          },
          [f] { return std::to_string(*f); }};
  e.range = range.declared ? range.text() : "";
  e.needs_range = true;
  e.has_range = range.declared;
  addEntry(key, std::move(e));
}

void ConfigSchema::add(const std::string& key, double* f, const std::string& doc, Range range) {
  Entry e{doc, "float",
          [f, range](const std::string& v) {
            const std::string t = trim(v);
            size_t pos = 0;
            double x = 0;
            try {
              x = std::stod(t, &pos);
            } catch (...) {
              pos = 0;
            }
            if (t.empty() || pos != t.size() || !std::isfinite(x))
              throw std::invalid_argument("expected a number, got '" + t + "'");
            checkRange(x, range, t);
            *f = x;
          },
          [f] { return fmtDouble(*f); }};
  e.range = range.declared ? range.text() : "";
  e.needs_range = true;
  e.has_range = range.declared;
  addEntry(key, std::move(e));
}

void ConfigSchema::add(const std::string& key, std::string* f, const std::string& doc) {
  addEntry(key, {doc, "string", [f](const std::string& v) { *f = trim(v); },
                 [f] { return *f; }});
}

void ConfigSchema::addChoice(const std::string& key, std::string* f,
                             const std::vector<std::string>& choices, const std::string& doc) {
  std::string all;
  for (const auto& c : choices) all += (all.empty() ? "" : "|") + c;
  addEntry(key, {doc + " (" + all + ")", "choice",
                 [f, choices, all](const std::string& v) {
                   const std::string t = trim(v);
                   if (std::find(choices.begin(), choices.end(), t) == choices.end())
                     throw std::invalid_argument("expected one of " + all + ", got '" + t + "'");
                   *f = t;
                 },
                 [f] { return *f; }});
}

void ConfigSchema::add(const std::string& key, std::vector<double>* f, const std::string& doc) {
  addEntry(key, {doc, "list",
                 [f](const std::string& v) {
                   const YAML::Node n = scalarNode(v);
                   if (!n.IsSequence())
                     throw std::invalid_argument("expected a list [a, b, ...], got '" + v + "'");
                   std::vector<double> out;
                   try {
                     for (const auto& x : n) out.push_back(x.as<double>());
                   } catch (const YAML::Exception&) {
                     throw std::invalid_argument("expected a list of numbers, got '" + v + "'");
                   }
                   *f = out;
                 },
                 [f] {
                   std::string s = "[";
                   for (size_t i = 0; i < f->size(); ++i) s += (i ? ", " : "") + fmtDouble((*f)[i]);
                   return s + "]";
                 }});
}

void ConfigSchema::set(const std::string& key, const std::string& value,
                       const std::string& origin) {
  auto it = entries_.find(key);
  if (it == entries_.end()) {
    // Suggest keys that share the last component: a typo is the usual cause.
    const std::string leaf = key.substr(key.find_last_of('.') + 1);
    std::string hint;
    for (const auto& k : order_)
      if (k.size() >= leaf.size() && k.compare(k.size() - leaf.size(), leaf.size(), leaf) == 0)
        hint += (hint.empty() ? " (did you mean: " : ", ") + k;
    if (!hint.empty()) hint += ")";
    throw ConfigError(origin + ": unknown config key '" + key + "'" + hint);
  }
  try {
    it->second.parse(value);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(origin + ": bad value for '" + key + "': " + e.what());
  }
}

void ConfigSchema::loadYamlText(const std::string& text, const std::string& origin) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(origin + ": YAML parse error: " + e.what());
  }
  if (root.IsNull()) return;
  if (!root.IsMap()) throw ConfigError(origin + ": a config file must be a YAML map");
  std::vector<std::pair<std::string, YAML::Node>> leaves;
  flatten(root, "", &leaves);
  for (const auto& [k, n] : leaves) set(k, nodeText(n), origin);
}

void ConfigSchema::loadYamlFile(const std::string& path) {
  // A folder opens as an empty stream on Linux: it would silently run on the defaults.
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw ConfigError(path + ": is a folder, not a config file (give a .yaml preset)");
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot open config file");
  std::stringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw ConfigError(path + ": read error");
  loadYamlText(ss.str(), path);
}

void ConfigSchema::applyOverride(const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ConfigError("--set '" + assignment + "': expected key=value");
  set(trim(assignment.substr(0, eq)), assignment.substr(eq + 1), "--set");
}

std::string ConfigSchema::get(const std::string& key) const {
  auto it = entries_.find(key);
  if (it == entries_.end()) throw ConfigError("unknown config key '" + key + "'");
  return it->second.print();
}

std::vector<std::string> ConfigSchema::keys() const { return order_; }

std::vector<std::string> ConfigSchema::keysWithoutRange() const {
  std::vector<std::string> out;
  for (const auto& k : order_) {
    const Entry& e = entries_.at(k);
    if (e.needs_range && !e.has_range) out.push_back(k);
  }
  return out;
}

std::string ConfigSchema::range(const std::string& key) const {
  auto it = entries_.find(key);
  return it == entries_.end() ? "" : it->second.range;
}

std::map<std::string, std::string> ConfigSchema::values() const {
  std::map<std::string, std::string> m;
  for (const auto& [k, e] : entries_) m[k] = e.print();
  return m;
}

std::string ConfigSchema::toYaml() const {
  // Keys in binding order, grouped under their dotted prefixes.
  std::ostringstream o;
  std::vector<std::string> open;
  for (const auto& key : order_) {
    std::vector<std::string> parts;
    std::stringstream ss(key);
    for (std::string p; std::getline(ss, p, '.');) parts.push_back(p);
    size_t common = 0;
    while (common < open.size() && common + 1 < parts.size() && open[common] == parts[common])
      ++common;
    open.resize(common);
    for (size_t i = common; i + 1 < parts.size(); ++i) {
      o << std::string(2 * i, ' ') << parts[i] << ":\n";
      open.push_back(parts[i]);
    }
    const auto& e = entries_.at(key);
    std::string v = e.print();
    if (e.type == "string" || e.type == "choice") v = "\"" + v + "\"";
    o << std::string(2 * (parts.size() - 1), ' ') << parts.back() << ": " << v << "  # "
      << e.doc;
    if (!e.range.empty() && e.range != "any number") o << "; range " << e.range;
    o << "\n";
  }
  return o.str();
}

}  // namespace gvio
