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

TEST_CASE("BinaryReader: sizes beyond the file's end are refused before any allocation",
          "[util]") {
  test::TempDir dir;
  const std::string path = dir.File("damaged.idx");
  {
    BinaryWriter out(path);
    out.WriteI32(1 << 30);  // rows
    out.WriteI32(1 << 30);  // cols: 2^60 doubles claimed, 8 bytes follow
    out.WriteI32(CV_64F);
    out.WriteF64(1.0);
    out.Close();
  }
  // (GLVL_CHECK_THROWS evaluates its expression twice: a fresh reader each time.)
  GLVL_CHECK_THROWS(BinaryReader(path).ReadMat(), std::runtime_error,
                    "damaged.idx' is truncated or corrupt (a matrix of 1073741824 x 1073741824 "
                    "of 8 bytes, 8 bytes left)");
  // The first field read as a string's length: 2^30 bytes, 16 left.
  GLVL_CHECK_THROWS(BinaryReader(path).ReadString(), std::runtime_error,
                    "is truncated or corrupt (a string of 1073741824 bytes, 16 left)");
  {
    BinaryReader in(path);
    in.ReadI32();
    in.ReadI32();
    in.ReadI32();
    CHECK(in.ReadF64() == 1.0);
    CHECK(in.AtEnd());
    CHECK_THROWS_WITH(in.ReadU32(), Catch::Contains("damaged.idx' is truncated or corrupt"));
  }
  {
    BinaryWriter out(path);
    out.WriteI32(2);
    out.WriteI32(3);
    out.WriteI32(-4);  // not an OpenCV type
    out.Close();
  }
  GLVL_CHECK_THROWS(BinaryReader(path).ReadMat(), std::runtime_error,
                    "is corrupt (a matrix of 2 x 3, type -4)");
}

TEST_CASE("BinaryReader: a part of a file read from its bytes, positions counted", "[util]") {
  test::TempDir dir;
  const std::string path = dir.File("parts.idx");
  {
    BinaryWriter out(path);
    out.WriteString("head");
    out.WriteMat(cv::Mat(2, 3, CV_32F, cv::Scalar(1.5f)));
    out.WriteI32(7);
    out.Close();
  }
  BinaryReader in(path);
  CHECK(in.Position() == 0);
  in.ReadString();
  const std::uintmax_t start = in.Position();
  CHECK(start == 4 + 4);
  in.ReadMat();
  const std::uintmax_t end = in.Position();
  CHECK(end - start == 3 * 4 + 6 * 4);
  // The matrix's bytes alone, as an on-demand reader gets them.
  std::string bytes;
  {
    std::ifstream file(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(file), {});
  }
  BinaryReader part(path, bytes.substr(start, end - start));
  const cv::Mat mat = part.ReadMat();
  CHECK(mat.size() == cv::Size(3, 2));
  CHECK(mat.at<float>(1, 2) == 1.5f);
  CHECK(part.AtEnd());
  CHECK_THROWS_WITH(part.ReadI32(), Catch::Contains("parts.idx' is truncated or corrupt"));
}

}  // namespace
}  // namespace glvl
