// The files the benchmark's scenes are made of: where the turku maps and mosaics lie, and how
// the degraded map and the mosaics are written (scene_maps.cc).
#pragma once

#include <string>

#include "bench/bench.h"

namespace glvl::bench {

std::string TurkuTiles(const SuiteOptions& options);
// The turku map at 1 m/px, and the mosaic of `copies` copies of it (1: the map itself).
std::string DegradedMapPath(const SuiteOptions& options);
std::string MosaicPath(const SuiteOptions& options, int copies);
std::string ReadText(const std::string& path);
void WriteText(const std::string& path, const std::string& text);

// Writes the 1 m/px map and the n x n mosaic unless they are current (their marker files).
void WriteDegraded(const SuiteOptions& options);
void WriteMosaic(const SuiteOptions& options, int n);

}  // namespace glvl::bench
