#include "bench/tracking_report.h"

#include <algorithm>
#include <cstdlib>
#include <map>
#include <sstream>

#include "bench/report.h"
#include "libglvl/localization/evaluation.h"
#include "libglvl/localization/integrity.h"
#include "libglvl/util/check.h"

namespace glvl::bench {
namespace {

// The number of a frame record "00000012/frame_0040.jpg": 40; -1 when it has none.
int FrameNumber(const std::string& frame) {
  const std::size_t at = frame.rfind("frame_");
  return at == std::string::npos ? -1 : std::atoi(frame.c_str() + at + 6);
}

// The part of a composite scene's record ("00000012"), "" for a single map.
std::string PartOf(const std::string& frame) {
  const std::size_t slash = frame.find('/');
  return slash == std::string::npos ? "" : frame.substr(0, slash);
}

bool IsTracked(const RowResult& row) {
  for (const Method& method : Methods()) {
    if (method.name == row.method) return method.tracking;
  }
  return false;
}

double FramesPerSecond(const RowResult& row) {
  double seconds = 0;
  for (const FrameRecord& r : row.records) seconds += r.time_s;
  return seconds > 0 ? row.records.size() / seconds : 0;
}

}  // namespace

TrackingStats Tracking(const Scene& scene, const RowResult& row) {
  TrackingStats stats;
  stats.frames = static_cast<int>(row.records.size());
  stats.within_5m_pct = row.summary.within_5m_pct;
  stats.within_sigma_pct = row.summary.within_sigma_pct;
  stats.frames_per_s = FramesPerSecond(row);
  std::map<std::string, int> recovery;  // per part
  for (const FrameRecord& r : row.records) {
    stats.from_map += r.source == static_cast<int>(FixSource::kMap);
    stats.from_odometry += r.source == static_cast<int>(FixSource::kOdometry);
    stats.from_predicted += r.source == static_cast<int>(FixSource::kPredicted) ||
                            r.source == static_cast<int>(FixSource::kPrior);
    if (r.success) {
      stats.max_error_m = std::max(stats.max_error_m, r.error_m);
      stats.over_10m += r.error_m > 10;
      stats.false_fixes += IsFalseFix(r.error_m, r.sigma_m);
    }
    if (scene.blackout_end > 0) {
      const int number = FrameNumber(r.frame);
      auto [it, added] = recovery.emplace(PartOf(r.frame), -1);
      if (it->second < 0 && number >= scene.blackout_end && r.success && r.error_m <= 5) {
        it->second = number - scene.blackout_end + 1;
      }
    }
  }
  for (const auto& [part, frames] : recovery) stats.recovery_frames.push_back(frames);
  std::map<std::string, std::pair<int, int>> parts;  // frames, within 5 m
  std::map<std::string, bool> matched;
  for (const FrameRecord& r : row.records) {
    auto& [frames, within] = parts[PartOf(r.frame)];
    ++frames;
    within += r.success && r.error_m <= 5;
    matched[PartOf(r.frame)] = matched[PartOf(r.frame)] || r.map_error_m >= 0;
  }
  int frames = 0, within = 0;
  for (const auto& [part, counts] : parts) {
    ++stats.flights;
    if (!matched[part]) continue;
    ++stats.matched_flights;
    frames += counts.first;
    within += counts.second;
  }
  stats.matched_within_5m_pct = frames ? 100.0 * within / frames : 0;
  return stats;
}

namespace {

// The cold row (tracking off) of a tracked row's flights: the same scene's row of the method
// without "-track", or, for the blackout scene, the cold row of the same flights without it.
const RowResult* ColdRow(const Scene& scene, const RowResult& row,
                         const std::vector<RowResult>& rows) {
  const std::string base = row.method.substr(0, row.method.rfind("-track"));
  const RowResult* cold = nullptr;
  for (const RowResult& other : rows) {
    if (other.scene == row.scene && other.method == base) cold = &other;
  }
  if (cold == nullptr && scene.blackout_end > 0) {
    for (const RowResult& other : rows) {
      if (other.scene + "-blackout" == row.scene && !IsTracked(other)) cold = &other;
    }
  }
  return cold;
}

// The frames each flight took to be back within 5 m after its blackout: "3, 1, never frames".
std::string Recovered(const TrackingStats& t) {
  if (t.recovery_frames.empty()) return "-";
  std::string recovered;
  for (int frames : t.recovery_frames) {
    recovered += (recovered.empty() ? "" : ", ") +
                 (frames < 0 ? std::string("never") : std::to_string(frames));
  }
  return recovered + " frames";
}

}  // namespace

std::string TrackingSection(const std::vector<Scene>& scenes, const std::vector<RowResult>& rows) {
  std::ostringstream md;
  std::vector<std::string> targets;
  bool any = false;
  for (const RowResult& row : rows) {
    if (!IsTracked(row)) continue;
    if (!any) {
      md << "\n## Tracking\n\nFlights tracked frame to frame (issue 14): the map searched "
            "every few frames around the track, frame-to-frame motion in between, a Kalman "
            "filter with a Mahalanobis gate, re-localization when lost. Errors are of the "
            "reported (filtered) position; `cold` is the same preset localizing each frame on "
            "its own (tracking off) on the same flights.\n\n"
            "`false fixes`: off by more than max(5 m, 3 sigma_m). "
            "`matched flights`: the flights with at least one trusted map fix, and the share "
            "of their frames within 5 m (a flight whose map never matches cannot be tracked).\n\n"
            "| scene | method | frames | within 5 m | matched flights | worst error | > 10 m | "
            "false fixes | within 1 sigma | map / odometry / predicted | frames/s | cold "
            "frames/s | speed-up | after blackout |\n"
            "|---|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|---|\n";
      any = true;
    }
    const Scene& scene = FindScene(scenes, row.scene);
    const TrackingStats t = Tracking(scene, row);
    const RowResult* cold = ColdRow(scene, row, rows);
    const double cold_fps = cold ? FramesPerSecond(*cold) : 0;
    const std::string recovered = Recovered(t);
    md << "| " << row.scene << " | " << row.method << " | " << t.frames << " | "
       << Pct(t.within_5m_pct) << " | " << t.matched_flights << " of " << t.flights << ": "
       << Pct(t.matched_within_5m_pct) << " | " << Fmt(t.max_error_m, 1) << " m | " << t.over_10m
       << " | " << t.false_fixes << " | " << Pct(t.within_sigma_pct) << " | " << t.from_map
       << " / " << t.from_odometry << " / " << t.from_predicted << " | "
       << Fmt(t.frames_per_s, 1) << " | "
       << (cold ? Fmt(cold_fps, 1) : "-") << " | "
       << (cold && cold_fps > 0 ? Fmt(t.frames_per_s / cold_fps, 1) + "x" : "-") << " | "
       << recovered << " |\n";
    if (!scene.targeted) continue;
    const auto verdict = [](bool met) { return met ? "met" : "**missed**"; };
    if (scene.blackout_end == 0) {
      targets.push_back(GLVL_MESSAGE(
          row.scene << ": >= 95% within 5 m and none beyond 10 m: " << Pct(t.within_5m_pct)
                    << " (" << Pct(t.matched_within_5m_pct) << " on the " << t.matched_flights
                    << " flights the map matches), worst " << Fmt(t.max_error_m, 1) << " m: "
                    << verdict(t.within_5m_pct >= 95 && t.over_10m == 0)));
      targets.push_back(GLVL_MESSAGE(
          row.scene << ": >= 10 frames/s and >= 3x cold: " << Fmt(t.frames_per_s, 1)
                    << " frames/s, "
                    << (cold_fps > 0 ? Fmt(t.frames_per_s / cold_fps, 1) + "x" : "no cold row")
                    << ": " << verdict(t.frames_per_s >= 10 && cold_fps > 0 &&
                                       t.frames_per_s >= 3 * cold_fps)));
    } else {
      const bool met = !t.recovery_frames.empty() &&
                       std::all_of(t.recovery_frames.begin(), t.recovery_frames.end(),
                                   [](int frames) { return frames >= 1 && frames <= 5; });
      targets.push_back(GLVL_MESSAGE(row.scene << ": back within 5 m <= 5 frames after a "
                                                  "20-frame blackout, every flight: "
                                               << recovered << ": " << verdict(met)));
    }
  }
  if (!targets.empty()) {
    md << "\nTargets (issue 14, the cross-date xBD flights):\n\n";
    for (const std::string& target : targets) md << "- " << target << "\n";
  }
  return md.str();
}

}  // namespace glvl::bench
