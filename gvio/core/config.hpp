#pragma once
// Configuration binding. Each module owns a plain `Config` struct whose in-class initializers
// are the defaults. A ConfigSchema binds dotted keys ("frontend.grid.cell_px") to those fields
// once, with a doc string, and then: loads YAML presets (nested maps flatten to dotted keys),
// applies `--set key=value` overrides, rejects unknown keys by name, and prints the resolved
// configuration (as YAML with the docs as comments, or as a flat key/value list).
#include <functional>
#include <limits>
#include <stdexcept>
#include <map>
#include <string>
#include <vector>

namespace gvio {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The values a numeric key accepts, checked whenever the key is set (preset files and
// `--set`): a value outside is a ConfigError naming the key, the value and the range, before
// anything runs. Every int and float key declares one (config_test checks the whole system
// schema); Range() accepts any finite value (ints: any that fits an int).
struct Range {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_open = false;  // min itself excluded ("> min")
  bool declared = false;  // false: the default Range(), no range was given

  static Range between(double lo, double hi) { return {lo, hi, false, true}; }
  static Range atLeast(double lo) { return between(lo, std::numeric_limits<double>::infinity()); }
  // > lo, at most hi.
  static Range above(double lo, double hi = std::numeric_limits<double>::infinity()) {
    return {lo, hi, true, true};
  }
  static Range any() { return {-std::numeric_limits<double>::infinity(),
                               std::numeric_limits<double>::infinity(), false, true}; }
  bool contains(double v) const { return (min_open ? v > min : v >= min) && v <= max; }
  // "[3, 101]", ">= 0", "> 0", "(0, 1]", "" for any().
  std::string text() const;
};

class ConfigSchema {
 public:
  void add(const std::string& key, bool* field, const std::string& doc);
  void add(const std::string& key, int* field, const std::string& doc, Range range = {});
  void add(const std::string& key, double* field, const std::string& doc, Range range = {});
  void add(const std::string& key, std::string* field, const std::string& doc);
  void add(const std::string& key, std::vector<double>* field, const std::string& doc);
  // A string restricted to a set of choices (e.g. stereo matcher "klt|dense|searaft").
  void addChoice(const std::string& key, std::string* field, const std::vector<std::string>& choices,
                 const std::string& doc);

  // Loads a YAML file; every leaf must be a known key. `origin` names the file in errors.
  void loadYamlFile(const std::string& path);
  void loadYamlText(const std::string& text, const std::string& origin);
  // "key=value"; the value is parsed as the field's type (YAML scalar or [a, b] list).
  void applyOverride(const std::string& assignment);
  void set(const std::string& key, const std::string& value, const std::string& origin);

  bool has(const std::string& key) const { return entries_.count(key) > 0; }
  std::string get(const std::string& key) const;
  std::vector<std::string> keys() const;
  // Numeric (int, float) keys bound without a declared Range (should be none).
  std::vector<std::string> keysWithoutRange() const;
  std::string range(const std::string& key) const;  // Range::text() of the key, "" if none
  // Resolved values, as text.
  std::map<std::string, std::string> values() const;
  // YAML with nested maps and each doc as a comment; loadYamlText(toYaml()) round-trips.
  std::string toYaml() const;

 private:
  struct Entry {
    std::string doc;
    std::string type;
    std::function<void(const std::string&)> parse;  // throws std::invalid_argument
    std::function<std::string()> print;
    std::string range{};  // Range::text(); shown in toYaml() after the doc
    bool needs_range = false, has_range = false;
  };
  void addEntry(const std::string& key, Entry e);
  std::map<std::string, Entry> entries_;
  std::vector<std::string> order_;
};

}  // namespace gvio
