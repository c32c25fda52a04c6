// glvl-bench --dump-retrieval DIR: a row's retrieval stage written out, to be studied offline
// (bench/retrieval_study.py ranks it with FAISS's indexes; bench/README.md, "Region: why the
// reduced rows are scanned exactly").
//
// DIR/<scene>-<method>/ (with a part's name after it for a scene of parts) holds:
//  - patches.npy: patches x D float32 (NumPy's .npy), each patch's descriptor as the index ranks
//    by it (PatchDescriptors::Ranked: reduced for a region's index), zeros for a patch without;
//  - queries.npy: frames x D float32, each frame's query in that space (Localizer::Describe,
//    reduced as the index reduces), zeros for a frame without one;
//  - frames.json: the row, the index's shape (patches, dims, reduced or not, the shortlist the
//    reduced ranking passes on) and, per frame, its name, the patches whose window holds its centre
//    truth and Localizer::Retrieve's ranking (patches and scores, best first).
#pragma once

#include <functional>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "libglvl/retrieval/patch_index.h"

namespace glvl::bench {

// Writes `rows` rows of `cols` float32 values to `path` as a NumPy .npy file (format 1.0,
// C order), each row filled by `row(i, out)` (`out` holds cols floats), so that the rows are
// never all held at once. Throws std::runtime_error naming `path` when it cannot be written.
void WriteNpy(const std::string& path, int rows, int cols,
              const std::function<void(int, float*)>& row);

// One frame of a dump.
struct DumpedFrame {
  std::string name;
  cv::Mat query;                   // Localizer::Describe (the whole descriptor); may be empty
  std::vector<int> truth_patches;  // patches whose window holds the frame's centre truth
  std::vector<Candidate> ranked;   // Localizer::Retrieve, best first
};

// Writes `frames`' dump for `index` into `dir`/`name` (created) and returns that folder. `row`
// names the row in frames.json.
std::string DumpRetrieval(const std::string& dir, const std::string& name, const std::string& row,
                          const PatchIndex& index, const std::vector<DumpedFrame>& frames);

}  // namespace glvl::bench
