#pragma once
// Configuration binding. Each module owns a plain `Config` struct whose in-class initializers
// are the defaults. A ConfigSchema binds dotted keys ("frontend.grid.cell_px") to those fields
// once, with a doc string, and then: loads YAML presets (nested maps flatten to dotted keys),
// applies `--set key=value` overrides, rejects unknown keys by name, and prints the resolved
// configuration (as YAML with the docs as comments, or as a flat key/value list).
#include <functional>
#include <stdexcept>
#include <map>
#include <string>
#include <vector>

namespace gvio {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class ConfigSchema {
 public:
  void add(const std::string& key, bool* field, const std::string& doc);
  void add(const std::string& key, int* field, const std::string& doc);
  void add(const std::string& key, double* field, const std::string& doc);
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
  };
  void addEntry(const std::string& key, Entry e);
  std::map<std::string, Entry> entries_;
  std::vector<std::string> order_;
};

}  // namespace gvio
