// FrameRenderer: the true perspective view of a map, as flat ground, from a camera pose.
//
// For a flat ground and an ideal pinhole camera the map from ideal image coordinates to ground
// points is a homography; the ground-to-map-pixel step (through WGS 84 and the map's CRS) is
// smooth and nearly affine over a footprint. The renderer therefore:
//  1. computes the exact map pixel of a 9 x 9 grid of frame pixels (ray -> ground -> WGS 84 ->
//     map pixel, see camera_pose.h) and fits one homography map_from_ideal to these 81 exact
//     correspondences by least squares (cv::findHomography, method 0); its residual is well
//     under 0.1 map pixel for footprints of a few hundred metres;
//  2. adds the lens distortion by distorting the sample grid: each frame pixel is undistorted
//     once, at construction (PixelToNormalized), and the homography maps that ideal position to
//     the map, so a frame pixel samples exactly where its distorted ray lands;
//  3. reads only the map window the footprint covers, through GeoMap::Read(window, size), at the
//     frame's finest ground sample distance (never finer than the map, and at most 4 frame areas
//     of pixels), and samples it bilinearly (cv::remap).
// A pose is rejected when any frame pixel would sample outside the map or a hole (GeoMap's
// mask, eroded by one pixel so that no bilinear tap and no averaged map pixel touches no-data).
// No-data seen in any read is remembered in 8 x 8 map-pixel cells, so that later poses whose
// footprint covers a known hole are rejected without reading the map again.
//
// Determinism: remap, warp and morphology compute each output pixel independently, so their
// results do not depend on OpenCV's thread count.
#pragma once

#include <memory>
#include <opencv2/core.hpp>

#include "libglvl/camera/camera.h"
#include "libglvl/georef/geo_map.h"
#include "libglvl/simulation/camera_pose.h"

namespace glvl {

class SceneChange;

enum class RenderStatus {
  kOk,
  kOffMap,  // some frame pixel would see past the edge of the map, or the sky
  kHole,    // some frame pixel would see a hole or no-data area of the map
};

struct RenderStats {
  cv::Rect window;             // map pixels read
  cv::Size read_size;          // size they were read at
  double fit_residual_px = 0;  // largest homography residual on the grid, map pixels
};

class FrameRenderer {
 public:
  // Throws std::invalid_argument when `camera` is invalid or its distortion is not invertible.
  FrameRenderer(const GeoMap& map, const Camera& camera);
  ~FrameRenderer();

  const Camera& camera() const;
  // The largest angle between the optical axis and the ray of any frame pixel, degrees.
  double max_ray_angle_deg() const;

  // Renders the view from `pose` into `image` (BGR, 8-bit, the camera's size), with `change`
  // (may be null) painted on the map first. On kOffMap or kHole `image` is left empty.
  RenderStatus Render(const CameraPose& pose, const SceneChange* change, cv::Mat* image,
                      RenderStats* stats = nullptr);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace glvl
