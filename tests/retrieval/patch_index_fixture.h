// The index tests' common map and plugins: an 800 x 600 synthetic map at 0.5 m/px, SIFT (600
// features) and VLAD (16 words), patches of 100 px every 50.
#pragma once

#include <memory>
#include <string>

#include "libglvl/retrieval/patch_index.h"
#include "libglvl/testing/synthetic_map.h"
#include "plugins/builtin_plugins.h"
#include "tests/test_util.h"

namespace glvl {

struct IndexFixture {
  test::TempDir dir;
  GeoMap map = WriteSyntheticMap(dir.File("map.tif"), {800, 600}, 0.5, 11);
  Config config = Config::Parse(
      "detector: {name: sift, max_features: 600}\nretriever: {name: vlad, words: 16}\n"
      "index: {tiling: {size: 100, stride: 50}, min_resolution_m: 0.5, upsample: 1}\n");
  Config detector_block = config.Block("detector");
  Config retriever_block = config.Block("retriever");
  Config index_block = config.Block("index");
  std::unique_ptr<Detector> detector;
  std::unique_ptr<GlobalDescriptor> retriever;
  IndexOptions options;

  IndexFixture() {
    RegisterBuiltinPlugins();
    detector = DetectorRegistry().Create(detector_block);
    retriever = GlobalDescriptorRegistry().Create(retriever_block);
    options = IndexOptions::FromConfig(index_block);
  }
  std::string Signature() const {
    return PatchIndex::Signature(map, options, detector_block.ToYaml(), retriever_block.ToYaml());
  }
};

}  // namespace glvl
