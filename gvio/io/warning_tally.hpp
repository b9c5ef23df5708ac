#pragma once
// What a dataset reader skipped or found odd, counted by kind with the first example; each
// kind becomes one line of DatasetReader::warnings(): "<kind>: <count> (first: <example>)",
// or "<kind>" alone for a single occurrence without an example. Used by every reader.
#include <map>
#include <string>
#include <vector>

namespace gvio {

class WarningTally {
 public:
  void add(const std::string& kind, const std::string& example) {
    Entry& e = entries_[kind];
    if (e.count++ == 0) e.example = example;
  }
  std::vector<std::string> lines() const {
    std::vector<std::string> out;
    for (const auto& [kind, e] : entries_) {
      if (e.count == 1 && e.example.empty()) {
        out.push_back(kind);
        continue;
      }
      out.push_back(kind + ": " + std::to_string(e.count) +
                    (e.example.empty() ? "" : " (first: " + e.example + ")"));
    }
    return out;
  }

 private:
  struct Entry {
    size_t count = 0;
    std::string example;
  };
  std::map<std::string, Entry> entries_;
};

}  // namespace gvio
