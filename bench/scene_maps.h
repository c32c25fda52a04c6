// The maps the benchmark writes for its scenes (scene_maps.cc), and the small text files of its
// caches.
#pragma once

#include <string>

#include "libglvl/simulation/simulation_options.h"

namespace glvl::bench {

std::string ReadText(const std::string& path);
void WriteText(const std::string& path, const std::string& text);

// Writes `source` degraded by `degradation` to `path`, unless it is current (its marker file).
void WriteDegraded(const std::string& source, const MapDegradationOptions& degradation,
                   const std::string& path);
// Writes the mosaic of `copies` copies (a square: 4, 16, ...) of `source` to `path`, unless it is
// current.
void WriteMosaic(const std::string& source, int copies, const std::string& path);

}  // namespace glvl::bench
