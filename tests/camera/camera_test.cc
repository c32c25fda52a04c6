#include "libglvl/camera/camera.h"

#include <stdexcept>

#include "tests/test_util.h"

namespace glvl {
namespace {

TEST_CASE("Camera: reads a YAML camera and checks it", "[camera]") {
  test::TempDir dir;
  test::WriteText(dir.File("camera.yaml"),
                  "width: 4000\nheight: 2250\nfx: 2246.8\nfy: 2246.8\ncx: 1999.5\ncy: 1124.5\n"
                  "k1: 0.006\nk2: 0.016\n");
  const Camera camera = Camera::Load(dir.File("camera.yaml"));
  CHECK(camera.fx == 2246.8);
  CHECK(camera.k2 == 0.016);
  CHECK(camera.HasDistortion());
  test::WriteText(dir.File("typo.yaml"),
                  "width: 40\nheight: 20\nfx: 20\nfy: 20\ncx: 19.5\ncy: 9.5\nk3: 1\n");
  GLVL_CHECK_THROWS(Camera::Load(dir.File("typo.yaml")), std::invalid_argument, "unknown key 'k3'");
  test::WriteText(dir.File("missing.yaml"), "width: 40\nheight: 20\nfx: 20\n");
  GLVL_CHECK_THROWS(Camera::Load(dir.File("missing.yaml")), std::invalid_argument,
                    "missing required key 'fy'");
  test::WriteText(dir.File("bad.yaml"), "width: 40\nheight: 20\nfx: -1\nfy: 20\ncx: 1\ncy: 1\n");
  GLVL_CHECK_THROWS(Camera::Load(dir.File("bad.yaml")), std::invalid_argument,
                    "Camera.fx = -1, fy = 20, must be > 0");
}

TEST_CASE("Camera: resizing keeps pixel centres consistent", "[camera]") {
  Camera camera;
  camera.width = 4000;
  camera.height = 2250;
  camera.fx = camera.fy = 2246.8;
  camera.cx = 1999.5;
  camera.cy = 1124.5;
  const Camera small = camera.Resized(800, 450);
  CHECK(small.fx == Approx(449.36));
  CHECK(small.cx == Approx(399.5));  // still the image centre
  CHECK(small.cy == Approx(224.5));
  GLVL_CHECK_THROWS(camera.Resized(800, 800), std::invalid_argument, "not the same aspect ratio");
}

TEST_CASE("Camera: 35 mm equivalent focal length uses the diagonal", "[camera]") {
  // DJI FC300S: 20 mm equivalent, 94 degrees diagonal field of view.
  const Camera camera = Camera::FromFocal35mm(4000, 2250, 20);
  const double diagonal_fov = 2 * std::atan(std::hypot(4000, 2250) / 2 / camera.fx) * 180 / CV_PI;
  CHECK(diagonal_fov == Approx(94.5).margin(0.1));
  CHECK(camera.cx == 1999.5);
}

}  // namespace
}  // namespace glvl
