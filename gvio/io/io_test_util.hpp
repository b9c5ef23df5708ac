#pragma once
// Helpers shared by the io module's tests: the message of the runtime_error a call throws.
#include <functional>
#include <stdexcept>
#include <string>

namespace gvio::test {

// The what() of the std::runtime_error f throws, "" if it throws none.
inline std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

inline bool has(const std::string& s, const std::string& needle) {
  return s.find(needle) != std::string::npos;
}

}  // namespace gvio::test
