#include "libglvl/camera/frame_meta.h"

#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

#include "tests/test_util.h"

namespace glvl {
namespace {

TEST_CASE("FrameMeta: DJI EXIF and XMP tags of a bundled brighton frame", "[camera]") {
  const FrameMeta meta = ReadImageMeta(test::SourcePath("data/brighton/frames/DJI_0018.JPG"));
  // truth.csv: DJI_0018.JPG rel_alt_m 39.80, yaw_deg 45.00, pitch_deg -89.90, 20 mm equivalent.
  REQUIRE(meta.rel_alt_m);
  CHECK(*meta.rel_alt_m == 39.8);
  CHECK(*meta.yaw_deg == 45.0);
  CHECK(*meta.pitch_deg == -89.9);
  CHECK(*meta.focal_35mm == 20.0);
  CHECK(meta.ToString() == "rel_alt_m=39.8 yaw_deg=45 pitch_deg=-89.9 roll_deg=0 focal_35mm=20");
}

TEST_CASE("FrameMeta: an image without tags and a missing image", "[camera]") {
  test::TempDir dir;
  cv::imwrite(dir.File("plain.png"), cv::Mat(10, 10, CV_8UC1, cv::Scalar(5)));
  const FrameMeta meta = ReadImageMeta(dir.File("plain.png"));
  CHECK_FALSE(meta.rel_alt_m);
  CHECK(meta.ToString() == "none");
  GLVL_CHECK_THROWS(ReadImageMeta(dir.File("absent.jpg")), std::runtime_error, "absent.jpg");
}

TEST_CASE("FrameMeta: meta CSV with partial columns, empty cells and errors", "[camera]") {
  test::TempDir dir;
  test::WriteText(dir.File("meta.csv"), "frame,rel_alt_m,yaw_deg\nA.jpg,120.5,\nB.jpg,,-30\n");
  const auto metas = ReadFrameMetaCsv(dir.File("meta.csv"));
  REQUIRE(metas.size() == 2);
  CHECK(*metas.at("A.jpg").rel_alt_m == 120.5);
  CHECK_FALSE(metas.at("A.jpg").yaw_deg);
  CHECK(*metas.at("B.jpg").yaw_deg == -30);
  FrameMeta merged = metas.at("A.jpg");
  merged.Update(metas.at("B.jpg"));
  CHECK(*merged.rel_alt_m == 120.5);
  CHECK(*merged.yaw_deg == -30);
  test::WriteText(dir.File("bad.csv"), "frame,rel_alt_m\nA.jpg,high\n");
  GLVL_CHECK_THROWS(ReadFrameMetaCsv(dir.File("bad.csv")), std::invalid_argument,
                    "bad.csv:2: column 'rel_alt_m' = 'high' is not a number");
  test::WriteText(dir.File("cols.csv"), "frame,altitude_ft\nA.jpg,3\n");
  GLVL_CHECK_THROWS(ReadFrameMetaCsv(dir.File("cols.csv")), std::invalid_argument,
                    "no metadata column");
  test::WriteText(dir.File("noframe.csv"), "image,rel_alt_m\nA.jpg,3\n");
  GLVL_CHECK_THROWS(ReadFrameMetaCsv(dir.File("noframe.csv")), std::invalid_argument,
                    "no column frame");
}

}  // namespace
}  // namespace glvl
