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

TEST_CASE("FrameMeta: a per-frame position prior from the meta CSV", "[camera]") {
  test::TempDir dir;
  test::WriteText(dir.File("meta.csv"),
                  "frame,rel_alt_m,prior_lat,prior_lon,prior_sigma_m\n"
                  "A.jpg,100,60.45,22.27,20\nB.jpg,100,,,\n");
  const auto metas = ReadFrameMetaCsv(dir.File("meta.csv"));
  const FrameMeta& a = metas.at("A.jpg");
  CHECK(*a.prior_lat == 60.45);
  CHECK(*a.prior_lon == 22.27);
  CHECK(*a.prior_radius_m == kPriorSigmas * 20);  // 3 sigma
  CHECK_FALSE(metas.at("B.jpg").prior_lat);
  CHECK(a.ToString() == "rel_alt_m=100 prior_lat=60.45 prior_lon=22.27 prior_radius_m=60");
  FrameMeta merged = metas.at("B.jpg");
  merged.Update(a);  // the prior travels as one
  CHECK(*merged.prior_radius_m == 60);

  test::WriteText(dir.File("half.csv"), "frame,prior_lat,prior_lon\nA.jpg,60,22\n");
  GLVL_CHECK_THROWS(ReadFrameMetaCsv(dir.File("half.csv")), std::invalid_argument,
                    "a prior needs the three columns prior_lat, prior_lon and prior_sigma_m");
  test::WriteText(dir.File("cell.csv"),
                  "frame,prior_lat,prior_lon,prior_sigma_m\nA.jpg,60,,5\n");
  GLVL_CHECK_THROWS(ReadFrameMetaCsv(dir.File("cell.csv")), std::invalid_argument,
                    "cell.csv:2: prior_lat, prior_lon and prior_sigma_m are set together");
  test::WriteText(dir.File("range.csv"),
                  "frame,prior_lat,prior_lon,prior_sigma_m\nA.jpg,95,22,5\n");
  GLVL_CHECK_THROWS(ReadFrameMetaCsv(dir.File("range.csv")), std::invalid_argument,
                    "range.csv:2: prior 95, 22 +- 5 m: need |lat| <= 90");
}

}  // namespace
}  // namespace glvl
