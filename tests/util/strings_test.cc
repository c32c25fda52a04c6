#include "libglvl/util/strings.h"

#include "tests/test_util.h"

namespace glvl {
namespace {

TEST_CASE("HumanSeconds and HumanBytes: two figures, then whole numbers, in the next unit up",
          "[util]") {
  CHECK(HumanSeconds(0.5) == "0.5 s");
  CHECK(HumanSeconds(3.14159) == "3.1 s");
  CHECK(HumanSeconds(45.4) == "45 s");
  CHECK(HumanSeconds(90) == "1.5 min");
  CHECK(HumanSeconds(3599) == "60 min");
  CHECK(HumanSeconds(5 * 3600) == "5 h");
  CHECK(HumanSeconds(1000 * 3600.0) == "1000 h");
  CHECK(HumanBytes(512) == "512 B");
  CHECK(HumanBytes(640e3) == "640 kB");
  CHECK(HumanBytes(1.234e9) == "1.2 GB");
  CHECK(HumanBytes(2e15) == "2000 TB");
}

}  // namespace
}  // namespace glvl
