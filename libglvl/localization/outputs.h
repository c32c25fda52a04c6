// Writing a run's results: fixes.csv, track.geojson and the track.png plot.
#pragma once

#include <string>
#include <vector>

#include "libglvl/georef/geo_map.h"
#include "libglvl/localization/evaluation.h"

namespace glvl {

// fixes.csv: frame,lat,lon,heading_deg,sigma_m,pl_m,confidence,inliers,success,source,reason,
// map_lat,map_lon,map_sigma_m,map_status,time_s[,error_m,map_error_m] (the last two when
// `with_truth`): the reported position, then the frame's own map fix (FrameResult). Throws
// std::runtime_error when it cannot be written.
void WriteFixesCsv(const std::string& path, const std::vector<FrameResult>& results,
                   bool with_truth);

// track.geojson: a FeatureCollection with one Point per localized frame (properties: frame,
// heading_deg, sigma_m, pl_m, confidence, inliers, source, error_m when known), the LineString
// of the track, and, tracked, one Point per frame whose own map fix is not the reported point
// (properties: frame, kind "map_fix", map_status, sigma_m, confidence).
void WriteTrackGeoJson(const std::string& path, const std::vector<FrameResult>& results);

// track.png: the map (downsampled to at most `max_size` px) with the reported track in red,
// 1-sigma circles, the truth in green with a line from each truth to its fix, and, tracked, each
// frame's own map fix (where not the reported point) as a blue cross.
void WriteTrackPlot(const std::string& path, const GeoMap& map,
                    const std::vector<FrameResult>& results,
                    const std::map<std::string, LatLon>& truth, int max_size = 1200);

}  // namespace glvl
