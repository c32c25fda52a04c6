#include "libglvl/util/strings.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <sstream>

namespace glvl {

std::string ToLower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

std::string Trim(const std::string& text) {
  const auto is_space = [](unsigned char c) { return std::isspace(c) != 0; };
  auto begin = std::find_if_not(text.begin(), text.end(), is_space);
  auto end = std::find_if_not(text.rbegin(), text.rend(), is_space).base();
  return begin < end ? std::string(begin, end) : std::string();
}

bool EndsWithNoCase(const std::string& text, const std::string& suffix) {
  return text.size() >= suffix.size() &&
         ToLower(text.substr(text.size() - suffix.size())) == ToLower(suffix);
}

bool ParseDouble(const std::string& text, double* value) {
  const std::string trimmed = Trim(text);
  if (trimmed.empty()) return false;
  char* end = nullptr;
  errno = 0;
  const double parsed = std::strtod(trimmed.c_str(), &end);
  if (errno != 0 || end != trimmed.c_str() + trimmed.size() || !std::isfinite(parsed)) return false;
  *value = parsed;
  return true;
}

namespace {

// `value` to two significant figures below 10, as a whole number from 10 up, then `unit`.
std::string TwoFigures(double value, const char* unit) {
  std::ostringstream out;
  if (value < 10) {
    out << std::setprecision(2) << value;
  } else {
    out << std::fixed << std::setprecision(0) << value;
  }
  out << " " << unit;
  return out.str();
}

}  // namespace

std::string HumanSeconds(double seconds) {
  if (seconds < 60) return TwoFigures(seconds, "s");
  if (seconds < 3600) return TwoFigures(seconds / 60, "min");
  return TwoFigures(seconds / 3600, "h");
}

std::string HumanBytes(double bytes) {
  static const char* const kUnits[] = {"B", "kB", "MB", "GB", "TB"};
  int unit = 0;
  while (bytes >= 1000 && unit < 4) {
    bytes /= 1000;
    ++unit;
  }
  return TwoFigures(bytes, kUnits[unit]);
}

}  // namespace glvl
