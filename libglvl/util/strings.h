// Small string helpers shared by messages and parsers.
#pragma once

#include <sstream>
#include <string>
#include <vector>

namespace glvl {

// Joins `items` with `separator`: Join({"a", "b"}, ", ") == "a, b".
template <typename Container>
std::string Join(const Container& items, const std::string& separator = ", ") {
  std::ostringstream out;
  bool first = true;
  for (const auto& item : items) {
    if (!first) out << separator;
    out << item;
    first = false;
  }
  return out.str();
}

// Lower-cases ASCII letters.
std::string ToLower(std::string text);

// Removes leading and trailing white space.
std::string Trim(const std::string& text);

// True when `text` ends with `suffix`, ignoring ASCII case.
bool EndsWithNoCase(const std::string& text, const std::string& suffix);

// Parses the whole of `text` (surrounding white space allowed) as a finite double. Returns false,
// leaving *value unchanged, on an empty string, trailing characters, overflow, NaN or infinity.
bool ParseDouble(const std::string& text, double* value);

// A duration for people, two significant figures below 10, whole from 10 up: "0.5 s", "45 s",
// "3.5 min", "12 h".
std::string HumanSeconds(double seconds);
// A size for people in powers of 1000, figures as HumanSeconds(): "640 kB", "1.2 GB".
std::string HumanBytes(double bytes);

}  // namespace glvl
