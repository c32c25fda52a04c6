#include "tests/fuzz/fuzz_util.h"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <system_error>

#include "libglvl/util/check.h"

namespace glvl::fuzz {
namespace {

std::string* scratch = nullptr;

void RemoveScratch() {
  std::error_code ignored;
  if (scratch != nullptr) std::filesystem::remove_all(*scratch, ignored);
}

}  // namespace

const std::string& ScratchDir() {
  if (scratch == nullptr) {
    std::string pattern = (std::filesystem::temp_directory_path() / "glvl_fuzz_XXXXXX").string();
    GLVL_CHECK_IO(mkdtemp(pattern.data()) != nullptr, "cannot make a folder like " << pattern);
    scratch = new std::string(pattern);
    std::atexit(RemoveScratch);
  }
  return *scratch;
}

std::string WriteInput(const std::string& name, const std::uint8_t* data, std::size_t size) {
  const std::string path = ScratchDir() + "/" + name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  GLVL_CHECK_IO(out.good(), "cannot write " << path);
  return path;
}

void Report(const std::string& rejection) {
  if (std::getenv("GLVL_FUZZ_VERBOSE") == nullptr) return;
  std::cerr << (rejection.empty() ? "accepted" : "rejected: " + rejection) << "\n";
}

}  // namespace glvl::fuzz
