// The index targets' map, config and real index (index_fuzzer.cc, reduced_index_fuzzer.cc).
//
// An input is an index file's body: what follows the header (magic, format version, signature).
// A target writes the header of its own map and config before it, as a real file has it, so that
// every input reaches the body; a wrong magic, version or signature is refused by the header
// checks, which tests/retrieval covers with known answers. Set GLVL_FUZZ_WRITE_SEED=FILE to write
// the body of the real index (the target's seed, corpus/<target>/valid) to FILE.
#pragma once

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>

#include "libglvl/retrieval/patch_index.h"
#include "libglvl/testing/synthetic_map.h"
#include "libglvl/util/check.h"
#include "plugins/builtin_plugins.h"
#include "tests/fuzz/fuzz_util.h"

namespace glvl::fuzz {

// A 150 x 100 m map cut into patches by `index_config` (an index block), SIFT features in grid
// cells (FeatureCells) and a two-word VLAD: a small seed.
struct IndexSetup {
  GeoMap map = WriteSyntheticMap(fuzz::ScratchDir() + "/map.tif", {300, 200}, 0.5, 11);
  Config detector_block = Config::Parse("{name: sift, max_features: 8}");
  Config retriever_block = Config::Parse("{name: vlad, words: 2}");
  Config index_block;
  std::unique_ptr<Detector> detector;
  std::unique_ptr<GlobalDescriptor> retriever;
  IndexOptions options;
  std::string signature;
  std::string header;  // the bytes before the body in a file of this map and config

  explicit IndexSetup(const std::string& index_config)
      : index_block(Config::Parse(index_config)) {
    RegisterBuiltinPlugins();
    detector = DetectorRegistry().Create(detector_block);
    retriever = GlobalDescriptorRegistry().Create(retriever_block);
    options = IndexOptions::FromConfig(index_block);
    signature = PatchIndex::Signature(map, options, detector_block.ToYaml(),
                                      retriever_block.ToYaml());
    const PatchIndex index = PatchIndex::Build(map, options, *detector, retriever.get(), signature);
    const std::string path = fuzz::ScratchDir() + "/real.idx";
    index.Save(path, *retriever);
    std::ifstream in(path, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    // Magic (u32 length + text), version (u32), signature (u32 length + text).
    std::uint32_t magic_size = 0;
    bytes.copy(reinterpret_cast<char*>(&magic_size), 4);
    const std::size_t header_size = 4 + magic_size + 4 + 4 + signature.size();
    GLVL_CHECK(bytes.size() > header_size);
    header = bytes.substr(0, header_size);
    if (const char* seed = std::getenv("GLVL_FUZZ_WRITE_SEED")) {
      std::ofstream(seed, std::ios::binary) << bytes.substr(header_size);
    }
  }
};

// One input: the body after `setup`'s header, loaded, every patch ranked against its own ranked
// and whole descriptors (for a reduced index the second re-ranks whole descriptors read from the
// file) and its features read.
inline void FuzzIndexBody(const IndexSetup& setup, const std::uint8_t* data, std::size_t size) {
  std::string file = setup.header;
  file.append(reinterpret_cast<const char*>(data), size);
  const std::string path = fuzz::WriteInput(
      "index.idx", reinterpret_cast<const std::uint8_t*>(file.data()), file.size());
  fuzz::ExpectContractErrors([&] {
    const PatchIndex index =
        PatchIndex::Load(path, setup.map, setup.options, setup.retriever.get(), setup.signature);
    for (std::size_t i = 0; i < index.entries().size(); ++i) {
      const cv::Mat descriptor = index.descriptors().Ranked(i);
      if (!descriptor.empty()) index.TopK(descriptor, 1);
      const cv::Mat whole = index.descriptors().Whole(i);
      if (!whole.empty()) index.TopK(whole, 1);
      index.PatchFeatures(static_cast<int>(i));
    }
  });
}

}  // namespace glvl::fuzz
