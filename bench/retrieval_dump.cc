#include "bench/retrieval_dump.h"

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "libglvl/util/check.h"

namespace glvl::bench {

using Json = nlohmann::ordered_json;

void WriteNpy(const std::string& path, int rows, int cols,
              const std::function<void(int, float*)>& row) {
  GLVL_CHECK(rows >= 0 && cols >= 0);
  std::ofstream out(path, std::ios::binary);
  GLVL_CHECK_IO(out, "cannot write '" << path << "'");
  // NumPy's format 1.0: magic, version, a little-endian u16 header length, then the header (a
  // Python dict) padded with spaces and a newline so that the data starts at a multiple of 64.
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (" +
                       std::to_string(rows) + ", " + std::to_string(cols) + "), }";
  const std::size_t preamble = 10;
  header.append(63 - (preamble + header.size()) % 64, ' ');
  header += '\n';
  const std::uint16_t length = static_cast<std::uint16_t>(header.size());
  out.write("\x93NUMPY\x01\x00", 8);
  const char length_bytes[2] = {static_cast<char>(length & 0xff), static_cast<char>(length >> 8)};
  out.write(length_bytes, 2);
  out << header;
  std::vector<float> values(static_cast<std::size_t>(cols));
  for (int i = 0; i < rows; ++i) {
    std::fill(values.begin(), values.end(), 0.0f);
    row(i, values.data());
    out.write(reinterpret_cast<const char*>(values.data()),
              static_cast<std::streamsize>(values.size() * sizeof(float)));
  }
  GLVL_CHECK_IO(out.flush(), "cannot write '" << path << "'");
}

std::string DumpRetrieval(const std::string& dir, const std::string& name, const std::string& row,
                          const PatchIndex& index, const std::vector<DumpedFrame>& frames) {
  const PatchDescriptors& descriptors = index.descriptors();
  GLVL_CHECK_ARG(!descriptors.empty(),
                 row << ": its retriever gives the patches no global descriptor to dump");
  const std::string folder = dir + "/" + name;
  std::filesystem::create_directories(folder);
  const bool reduced = !descriptors.reduction().empty();
  const int dims = reduced ? descriptors.reduction().output_dims() : descriptors.dims();
  const int patches = static_cast<int>(index.entries().size());
  const auto copy = [dims](const cv::Mat& from, float* out) {
    if (from.empty()) return;
    GLVL_CHECK(from.type() == CV_32F && static_cast<int>(from.total()) == dims);
    std::copy(from.ptr<float>(), from.ptr<float>() + dims, out);
  };
  WriteNpy(folder + "/patches.npy", patches, dims,
           [&](int i, float* out) { copy(descriptors.Ranked(i), out); });
  WriteNpy(folder + "/queries.npy", static_cast<int>(frames.size()), dims, [&](int i, float* out) {
    const cv::Mat& query = frames[i].query;
    copy(reduced && !query.empty() ? descriptors.reduction().Apply(query) : query, out);
  });
  Json json;
  json["row"] = row;
  json["patches"] = patches;
  json["dims"] = dims;
  json["reduced"] = reduced;
  json["shortlist"] = reduced ? PatchDescriptors::kShortlist : 0;
  Json list = Json::array();
  for (const DumpedFrame& frame : frames) {
    Json entry;
    entry["name"] = frame.name;
    entry["truth_patches"] = frame.truth_patches;
    Json ranked = Json::array(), scores = Json::array();
    for (const Candidate& candidate : frame.ranked) {
      ranked.push_back(candidate.patch);
      scores.push_back(candidate.score);
    }
    entry["ranked"] = ranked;
    entry["scores"] = scores;
    list.push_back(entry);
  }
  json["frames"] = list;
  std::ofstream out(folder + "/frames.json");
  out << json.dump(1) << "\n";
  GLVL_CHECK_IO(out.flush(), "cannot write '" << folder << "/frames.json'");
  return folder;
}

}  // namespace glvl::bench
