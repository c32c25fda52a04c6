// Error handling for glvl.
//
// glvl reports two kinds of failure, as COLMAP and Ceres do:
//  - Contract and input errors throw. std::invalid_argument for a bad value supplied by the caller
//    (an option out of range, a config key that does not exist, a CSV with the wrong columns);
//    std::runtime_error for an environment fault (a file that cannot be read, a GDAL failure).
//    The message names the file, key or value at fault, because it is shown to the user as is.
//  - Expected algorithmic failures (a frame that overlaps nothing, too few inliers) are not
//    exceptions: they come back as a result with `success = false` and a reason.
// The library never aborts and never prints.
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace glvl {

// Builds a message from stream insertions: GLVL_MESSAGE("x = " << x).
#define GLVL_MESSAGE(stream_expr) \
  ([&]() {                        \
    std::ostringstream glvl_out_; \
    glvl_out_ << stream_expr;     \
    return glvl_out_.str();       \
  }())

// Throws std::invalid_argument with the streamed message when `cond` is false.
//   GLVL_CHECK_ARG(max_features > 0, "SiftOptions.max_features = " << max_features << ", must be >
//   0");
#define GLVL_CHECK_ARG(cond, stream_expr)                                \
  do {                                                                   \
    if (!(cond)) throw std::invalid_argument(GLVL_MESSAGE(stream_expr)); \
  } while (false)

// Throws std::runtime_error with the streamed message when `cond` is false.
#define GLVL_CHECK_IO(cond, stream_expr)                              \
  do {                                                                \
    if (!(cond)) throw std::runtime_error(GLVL_MESSAGE(stream_expr)); \
  } while (false)

#define GLVL_THROW_ARG(stream_expr) throw std::invalid_argument(GLVL_MESSAGE(stream_expr))
#define GLVL_THROW_IO(stream_expr) throw std::runtime_error(GLVL_MESSAGE(stream_expr))

// An internal invariant: a failure is a bug in glvl, reported with its source location.
#define GLVL_CHECK(cond)                                                                   \
  do {                                                                                     \
    if (!(cond))                                                                           \
      throw std::logic_error(                                                              \
          GLVL_MESSAGE(__FILE__ << ":" << __LINE__ << ": internal check failed: " #cond)); \
  } while (false)

// The one form of a check in an options struct's IsValid(std::string* error): when `cond` is false,
// sets *error (when not null) to "<name> = <value>, must be <requirement>" and returns false.
//   GLVL_REQUIRE(max_features > 0, "SiftOptions.max_features", max_features, "> 0");
#define GLVL_REQUIRE(cond, name, value, requirement)                                  \
  do {                                                                                \
    if (!(cond)) {                                                                    \
      if (error != nullptr) {                                                         \
        *error = GLVL_MESSAGE(name << " = " << value << ", must be " << requirement); \
      }                                                                               \
      return false;                                                                   \
    }                                                                                 \
  } while (false)

// Validates an options struct: throws std::invalid_argument with its IsValid() message, prefixed
// by `where` (a Config::Where(), naming the file and block) when it is given.
template <typename Options>
void ThrowIfInvalid(const Options& options, const std::string& where = "") {
  std::string error;
  if (!options.IsValid(&error)) {
    throw std::invalid_argument(where.empty() ? error : where + ": " + error);
  }
}

}  // namespace glvl
