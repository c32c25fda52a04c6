// Seeds for the simulator's independent random streams (internal to the simulation layer).
//
// Each stream (the flight, one frame's imaging, one change cell, ...) gets its own cv::RNG whose
// state mixes the user's seed, the stream and its indices with SplitMix64, so that streams do not
// overlap and a frame does not depend on what was drawn for other frames.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>

namespace glvl::simulation_internal {

enum class Stream : std::uint64_t {
  kFlight = 1,
  kImaging = 2,
  kChange = 3,
  kSeason = 4,
  kMeta = 5,
  kDrop = 6,
};

inline std::uint64_t SplitMix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// A generator for `stream` with indices `a`, `b` under `seed`.
inline cv::RNG StreamRng(int seed, Stream stream, std::int64_t a = 0, std::int64_t b = 0) {
  std::uint64_t state = SplitMix64(static_cast<std::uint64_t>(static_cast<std::int64_t>(seed)));
  state = SplitMix64(state ^ static_cast<std::uint64_t>(stream));
  state = SplitMix64(state ^ static_cast<std::uint64_t>(a));
  state = SplitMix64(state ^ static_cast<std::uint64_t>(b));
  return cv::RNG(state == 0 ? 1 : state);  // cv::RNG treats 0 as "use the default state"
}

}  // namespace glvl::simulation_internal
