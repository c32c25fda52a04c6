#include "libglvl/util/binary_io.h"

#include <filesystem>
#include <stdexcept>

#include "tests/test_util.h"

namespace glvl {
namespace {

namespace fs = std::filesystem;

TEST_CASE("BinaryWriter: the file appears only complete; an abandoned write leaves the old one",
          "[util]") {
  test::TempDir dir;
  const std::string path = dir.File("index.idx");
  {
    BinaryWriter out(path);
    out.WriteString("first");
    CHECK_FALSE(fs::exists(path));  // still "<path>.partial"
    CHECK(fs::exists(path + ".partial"));
    out.Close();
  }
  CHECK(fs::exists(path));
  CHECK_FALSE(fs::exists(path + ".partial"));
  {
    BinaryReader in(path);
    CHECK(in.ReadString() == "first");
  }
  // A write that never reaches Close() (an exception on the way) removes its partial file and
  // leaves the complete one in place.
  try {
    BinaryWriter out(path);
    out.WriteString("second, never finished");
    throw std::runtime_error("disk full");
  } catch (const std::runtime_error&) {
  }
  CHECK_FALSE(fs::exists(path + ".partial"));
  BinaryReader in(path);
  CHECK(in.ReadString() == "first");
  // A folder that cannot be written is named.
  GLVL_CHECK_THROWS(BinaryWriter(dir.File("no/such/folder/x.idx")), std::runtime_error,
                    "cannot write '");
}

}  // namespace
}  // namespace glvl
