// Helpers shared by the Catch2 tests.
#pragma once

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>

namespace glvl::test {

// A fresh directory under the system temp folder, removed with its contents on destruction.
class TempDir {
 public:
  TempDir() {
    std::random_device random;
    path_ = std::filesystem::temp_directory_path() /
            ("glvl_test_" + std::to_string(random()) + std::to_string(random()));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  // The path of `name` inside the directory.
  std::string File(const std::string& name) const { return (path_ / name).string(); }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// Writes `text` to `path`, replacing it.
inline void WriteText(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

// The bytes of `path` ("" when it cannot be read).
inline std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// The path of a file in the project source tree, e.g. SourcePath("data/brighton/truth.csv").
inline std::string SourcePath(const std::string& relative) {
  return std::string(GLVL_SOURCE_DIR) + "/" + relative;
}

// The path of a file in ../shared/data (only in tests built when GLVL_HAVE_SHARED_DATA).
inline std::string SharedPath(const std::string& relative) {
  return std::string(GLVL_SHARED_DATA) + "/" + relative;
}

}  // namespace glvl::test

// Checks that `expr` throws `type` with a message containing `substring`.
#define GLVL_CHECK_THROWS(expr, type, substring)         \
  do {                                                   \
    CHECK_THROWS_AS(expr, type);                         \
    CHECK_THROWS_WITH(expr, Catch::Contains(substring)); \
  } while (false)
