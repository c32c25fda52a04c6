// What every fuzz target shares (tests/fuzz/README.md).
//
// A target feeds its input to one of glvl's loaders, as the file a user would give it. A loader
// may reject bad input only as the library's contract says (libglvl/util/check.h): with
// std::invalid_argument or std::runtime_error and a message. Anything else is a finding: a
// crash, a sanitizer report, an internal check (std::logic_error), another library's exception
// let through (cv::Exception, std::out_of_range ...), or an empty message.
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace glvl::fuzz {

// A folder of this process's own, made on first use and removed at exit.
const std::string& ScratchDir();

// Writes the input to `name` in ScratchDir() and returns the file's path.
std::string WriteInput(const std::string& name, const std::uint8_t* data, std::size_t size);

// For GLVL_FUZZ_VERBOSE: prints "accepted" for an empty `rejection`, else "rejected: ...".
void Report(const std::string& rejection);

// Runs `load`; a rejection by the contract returns normally, anything else propagates. With
// GLVL_FUZZ_VERBOSE set, prints "accepted" or "rejected: <message>" (to see what a seed reaches).
template <typename Load>
void ExpectContractErrors(Load&& load) {
  std::string rejection;
  try {
    load();
  } catch (const std::invalid_argument& e) {
    rejection = e.what();
    if (rejection.empty()) throw std::logic_error("std::invalid_argument without a message");
  } catch (const std::runtime_error& e) {
    rejection = e.what();
    if (rejection.empty()) throw std::logic_error("std::runtime_error without a message");
  }
  Report(rejection);
}

}  // namespace glvl::fuzz

// The libFuzzer entry points: each target defines the first, and the second when it has set-up to
// do once (a map, an index).
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);
extern "C" __attribute__((weak)) int LLVMFuzzerInitialize(int* argc, char*** argv);
