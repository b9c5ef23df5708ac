#pragma once
// Small strict text parsing helpers shared by the dataset and trajectory readers. Strict
// means: the whole field must be consumed, so "1.5abc" or "" is an error, never a 1.5 or 0.
#include <cstdint>
#include <string>
#include <vector>

namespace gvio::text {

// Removes leading/trailing spaces, tabs and '\r' (EuRoC's CSVs may have CRLF endings).
std::string trim(const std::string& s);
// Splits on `sep` and trims every field.
std::vector<std::string> split(const std::string& s, char sep);
// Splits on runs of whitespace.
std::vector<std::string> splitWhitespace(const std::string& s);

// Whole-field parses; false on empty, trailing garbage or overflow. parseDouble accepts
// "nan"/"inf" (the caller decides what a non-finite value means).
bool parseDouble(const std::string& s, double* out);
bool parseInt64(const std::string& s, int64_t* out);

// "file:line: message", the one shape of every reader error.
std::string where(const std::string& path, size_t line);

}  // namespace gvio::text
