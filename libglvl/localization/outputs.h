// Writing a run's results: fixes.csv, track.geojson and the track.png plot.
#pragma once

#include <string>
#include <vector>

#include "libglvl/georef/geo_map.h"
#include "libglvl/localization/evaluation.h"

namespace glvl {

// fixes.csv: frame,lat,lon,heading_deg,sigma_m,inliers,success,reason,time_s[,error_m]
// (error_m when `with_truth`). Throws std::runtime_error when it cannot be written.
void WriteFixesCsv(const std::string& path, const std::vector<FrameResult>& results,
                   bool with_truth);

// track.geojson: a FeatureCollection with one Point per localized frame (properties: frame,
// heading_deg, sigma_m, inliers, error_m when known) and the LineString of the track.
void WriteTrackGeoJson(const std::string& path, const std::vector<FrameResult>& results);

// track.png: the map (downsampled to at most `max_size` px) with the predicted track in red,
// 1-sigma circles, and the truth in green with a line from each truth to its fix.
void WriteTrackPlot(const std::string& path, const GeoMap& map,
                    const std::vector<FrameResult>& results,
                    const std::map<std::string, LatLon>& truth, int max_size = 1200);

}  // namespace glvl
