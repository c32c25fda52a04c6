// Every options struct's ToConfig() reads back to the same options (the Bind() pattern,
// libglvl/util/options.h), with values other than the defaults.
#include <string>

#include "libglvl/estimators/homography.h"
#include "libglvl/estimators/homography_refinement.h"
#include "libglvl/feature/matcher.h"
#include "libglvl/georef/tiling.h"
#include "libglvl/retrieval/patch_index.h"
#include "libglvl/retrieval/vlad.h"
#include "plugins/dnn/dnn.h"
#include "plugins/dnn/lightglue.h"
#include "plugins/orb/orb.h"
#include "plugins/sift/sift.h"
#include "tests/test_util.h"

namespace glvl {
namespace {

// The written block holds `expected`, and reading it back writes the same block again.
template <typename Options>
void CheckRoundTrip(const Options& options, const std::string& expected) {
  const std::string yaml = options.ToConfig().ToYaml();
  CAPTURE(yaml);
  CHECK(yaml.find(expected) != std::string::npos);
  Config again = Config::Parse(yaml, "written.yaml");
  CHECK(Options::FromConfig(again).ToConfig().ToYaml() == yaml);
  CHECK(again.ToYaml() == yaml);  // nothing was missing, so nothing was written back
}

TEST_CASE("Options: every struct's ToConfig reads back to the same options", "[localization]") {
  RansacOptions ransac;
  ransac.method = RansacMethod::kUsac;
  ransac.min_inliers = 17;
  CheckRoundTrip(ransac, "method: usac\n");
  RefinementOptions refinement;
  refinement.loss = RobustLoss::kSoftL1;
  CheckRoundTrip(refinement, "loss: soft_l1\n");
  TilingOptions tiling;
  tiling.unit = TileUnit::kPixels;
  tiling.size = 300;
  CheckRoundTrip(tiling, "unit: px\n");
  IndexOptions index;
  index.tiling = tiling;
  index.descriptor_dims = 128;
  CheckRoundTrip(index, "tiling:\n  size: 300.0\n  stride: 75.0\n  unit: px\n");
  MatcherOptions matcher;
  matcher.ratio = 0.7;
  CheckRoundTrip(matcher, "ratio: 0.7\n");
  VladOptions vlad;
  vlad.words = 32;
  CheckRoundTrip(vlad, "words: 32\n");
  SiftOptions sift;
  sift.root_sift = false;
  CheckRoundTrip(sift, "root_sift: false\n");
  OrbOptions orb;
  orb.fast_threshold = 9;
  CheckRoundTrip(orb, "fast_threshold: 9\n");
  DnnDetectorOptions dnn;
  dnn.max_features = 500;
  CheckRoundTrip(dnn, "max_features: 500\n");
  DnnRetrieverOptions retriever;
  retriever.gem_p = 3;
  CheckRoundTrip(retriever, "gem_p: 3.0\n");
  LightGlueOptions lightglue;
  lightglue.max_keypoints = 256;
  CheckRoundTrip(lightglue, "max_keypoints: 256\n");
}

}  // namespace
}  // namespace glvl
