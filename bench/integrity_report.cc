#include "bench/integrity_report.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "bench/report.h"
#include "libglvl/localization/integrity.h"
#include "libglvl/localization/presets.h"

namespace glvl::bench {
namespace {

// The scene classes the targets are per: same-source (frames rendered from the map
// searched), cross-date, and real frames (brighton).
std::string SceneClass(const Scene& scene) {
  if (!scene.simulated) return "real frames";
  return scene.cross_date ? "cross-date" : "same-source";
}

// The default preset and its no-heading twin: the rows the targets are judged on.
bool IsDefaultMethod(const RowResult& row) {
  const std::string preset = DefaultPresetName();
  return row.method == preset || row.method == preset + "-no-heading";
}

// A fit (reported or rejected, with its confidence) as the threshold curve sees it.
struct Fit {
  double confidence, error_m, sigma_m;
};

// The default preset's fits of a set of rows, and the frames of those rows.
struct FitPool {
  int frames = 0;
  std::vector<Fit> fits;
};

// The default preset's fits per scene class (rows cached before integrity left out).
std::map<std::string, FitPool> DefaultFits(const std::vector<Scene>& scenes,
                                           const std::vector<RowResult>& rows) {
  std::map<std::string, FitPool> pools;
  for (const RowResult& row : rows) {
    if (!IsDefaultMethod(row) || !Integrity(row).measured) continue;
    FitPool& pool = pools[SceneClass(FindScene(scenes, row.scene))];
    pool.frames += static_cast<int>(row.records.size());
    for (const FrameRecord& r : row.records) {
      if (r.confidence < 0 || r.fit_error_m < 0) continue;
      pool.fits.push_back(
          {r.confidence, r.success ? IntegrityError(row, r) : r.fit_error_m, r.sigma_m});
    }
  }
  return pools;
}

// The fits of `pool` a threshold `t` keeps, and the false fixes among them.
struct Kept {
  int kept = 0, false_fixes = 0;
};

Kept KeptAt(const FitPool& pool, double t) {
  Kept k;
  for (const Fit& f : pool.fits) {
    if (f.confidence < t) continue;
    ++k.kept;
    k.false_fixes += IsFalseFix(f.error_m, f.sigma_m);
  }
  return k;
}

const double kThresholds[] = {0, 0.5, 0.7, 0.8, 0.9, 0.95, 0.99};

}  // namespace

double IntegrityError(const RowResult& row, const FrameRecord& record) {
  return row.has_alt && record.error_alt_m >= 0 ? record.error_alt_m : record.error_m;
}

IntegrityStats Integrity(const RowResult& row) {
  IntegrityStats s;
  s.frames = static_cast<int>(row.records.size());
  if (row.preset.empty()) return s;  // the naive baseline has no integrity check
  int within_sigma = 0, within_pl = 0, rejected = 0;
  for (const FrameRecord& r : row.records) {
    if (r.confidence < 0) continue;
    s.measured = true;
    ++s.fits;
    if (r.rejected) {
      ++rejected;
      continue;
    }
    const double error = IntegrityError(row, r);
    if (!r.success || error < 0) continue;
    ++s.reported;
    s.false_fixes += IsFalseFix(error, r.sigma_m);
    within_sigma += error <= r.sigma_m;
    within_pl += error <= r.pl_m;
    if (r.pl_m > 0) s.max_error_over_pl = std::max(s.max_error_over_pl, error / r.pl_m);
  }
  if (s.reported > 0) {
    s.within_sigma_pct = 100.0 * within_sigma / s.reported;
    s.within_pl_pct = 100.0 * within_pl / s.reported;
  }
  if (s.frames > 0) {
    s.availability_pct = 100.0 * s.reported / s.frames;
    s.rejected_pct = 100.0 * rejected / s.frames;
  }
  return s;
}

namespace {

// Per class, over the default preset's rows: fixes, within sigma, false fixes, frames.
struct ClassTotals {
  int frames = 0, reported = 0, within_sigma = 0, false_fixes = 0, beyond_pl = 0;
  double rejected_pct_max = 0;
};

// One table line per row whose integrity was measured; the default preset's rows summed per
// scene class into *classes.
std::string IntegrityRows(const std::vector<Scene>& scenes, const std::vector<RowResult>& rows,
                          std::map<std::string, ClassTotals>* classes_out) {
  std::ostringstream table;
  std::map<std::string, ClassTotals>& classes = *classes_out;
  for (const RowResult& row : rows) {
    const IntegrityStats s = Integrity(row);
    if (!s.measured) continue;
    const Scene* scene = &FindScene(scenes, row.scene);
    table << "| " << row.scene << " | " << row.method << " | " << s.frames << " | " << s.fits
          << " | " << s.reported << " (" << Pct(s.availability_pct) << ") | "
          << Pct(s.rejected_pct) << " | " << s.false_fixes << " | " << Pct(s.within_sigma_pct)
          << " | " << Pct(s.within_pl_pct) << " | " << Fmt(s.max_error_over_pl, 2) << " |\n";
    if (!IsDefaultMethod(row)) continue;
    ClassTotals& c = classes[SceneClass(*scene)];
    c.frames += s.frames;
    c.reported += s.reported;
    c.within_sigma += static_cast<int>(std::lround(s.within_sigma_pct / 100 * s.reported));
    c.false_fixes += s.false_fixes;
    c.beyond_pl += s.max_error_over_pl > 1;
    if (SceneClass(*scene) == "same-source") {
      c.rejected_pct_max = std::max(c.rejected_pct_max, s.rejected_pct);
    }
  }
  return table.str();
}

// The default preset per scene class, and the targets over them.
std::string ClassSection(const std::map<std::string, ClassTotals>& classes) {
  std::ostringstream md;
  md << "\nThe default preset (`" << DefaultPresetName()
     << "`, with and without a heading) per scene class:\n\n"
        "| class | frames | fixes | false fixes | within sigma (55-80%) | rows with an error "
        "beyond pl | most availability lost to the check in a row |\n|---|--:|--:|--:|--:|--:|--:|"
        "\n";
  int false_fixes = 0, beyond_pl = 0;
  double lost = 0;
  std::string bands;
  bool in_band = true;
  for (const auto& [name, c] : classes) {
    const double within = c.reported > 0 ? 100.0 * c.within_sigma / c.reported : 0;
    md << "| " << name << " | " << c.frames << " | " << c.reported << " | " << c.false_fixes
       << " | " << Pct(within) << " | " << c.beyond_pl << " | "
       << (name == "same-source" ? Pct(c.rejected_pct_max) : std::string("-")) << " |\n";
    false_fixes += c.false_fixes;
    beyond_pl += c.beyond_pl;
    lost = std::max(lost, c.rejected_pct_max);
    bands += (bands.empty() ? "" : ", ") + name + " " + Pct(within);
    in_band = in_band && within >= 55 && within <= 80;
  }
  const auto status = [](bool met) { return met ? std::string("met") : "**missed**"; };
  md << "\nTargets (issue 13, the default preset): zero false fixes over every scene: "
     << false_fixes << ", " << status(false_fixes == 0)
     << "; at most 5 points of availability lost on a same-source scene: " << Fmt(lost, 1)
     << " points, " << status(lost <= 5) << "; within sigma 55-80% per class: " << bands << ", "
     << status(in_band) << "; no error beyond pl_m: " << beyond_pl << " rows, "
     << status(beyond_pl == 0) << ".\n";
  return md.str();
}

// Availability and false fixes as integrity.min_confidence moves, over every default-preset fit.
std::string ThresholdCurve(const std::vector<Scene>& scenes, const std::vector<RowResult>& rows) {
  std::ostringstream md;
  md << "\nAs the threshold moves (default preset, every scene; availability: reported / "
        "frames; `"
     << "integrity.min_confidence` sets it):\n\n| min_confidence | availability | false fixes | "
        "false-fix rate |\n|--:|--:|--:|--:|\n";
  FitPool all;
  for (const auto& [name, pool] : DefaultFits(scenes, rows)) {
    all.frames += pool.frames;
    all.fits.insert(all.fits.end(), pool.fits.begin(), pool.fits.end());
  }
  for (double t : kThresholds) {
    const Kept k = KeptAt(all, t);
    md << "| " << Fmt(t, 2) << " | " << Pct(all.frames > 0 ? 100.0 * k.kept / all.frames : 0)
       << " | " << k.false_fixes << " | "
       << Pct(k.kept > 0 ? 100.0 * k.false_fixes / k.kept : 0) << " |\n";
  }
  return md.str();
}

}  // namespace

std::string IntegritySection(const std::vector<Scene>& scenes,
                             const std::vector<RowResult>& rows) {
  std::map<std::string, ClassTotals> classes;
  const std::string table = IntegrityRows(scenes, rows, &classes);
  if (table.empty()) return "";
  std::ostringstream md;
  const IntegrityOptions defaults;
  md << "\n## Integrity\n\n"
     << "Each fit gets a `confidence` (the probability that it is within 5 m, a logistic model of "
        "its evidence fitted by `bench/fit_confidence.py`); below "
     << Fmt(defaults.min_confidence, 2)
     << " it is not reported. `sigma_m` adds the map's accuracy (`map.accuracy_m`: 0 for the "
        "same-source scenes, whose frames are rendered from the map searched; 1 m for brighton's "
        "orthophoto of the same flight; otherwise the default, "
     << Fmt(IntegrityOptions::kDefaultMapAccuracyPx, 0)
     << " map pixels) to the fit's covariance; `pl_m` is the protection level at risk "
     << defaults.risk
     << ". A false fix is a reported one off by more than max(5 m, 3 sigma_m). Brighton is "
        "judged against `truth_centre.csv`. Fits: frames with a homography that passed the "
        "plausibility checks, reported or rejected; rejected: the share of frames the confidence "
        "check turned into a \"no fix\".\n\n"
     << "| scene | method | frames | fits | reported (availability) | rejected | false fixes | "
        "within sigma | within pl | max error / pl |\n|---|---|--:|--:|--:|--:|--:|--:|--:|--:|\n"
     << table;
  return md.str() + ClassSection(classes) + ThresholdCurve(scenes, rows);
}

void WriteIntegrityPlot(const std::string& path, const std::vector<Scene>& scenes,
                        const std::vector<RowResult>& rows) {
  const std::map<std::string, FitPool> classes = DefaultFits(scenes, rows);
  if (classes.empty()) return;
  const int width = 760, height = 480, left = 80, right = 30, top = 50, bottom = 60;
  cv::Mat image(height, width, CV_8UC3, cv::Scalar::all(255));
  const auto to_px = [&](double availability_pct, double false_pct) {
    // x: availability 0-100%; y: false-fix rate 0-20%.
    const double y = std::min(false_pct, 20.0) / 20 * (height - top - bottom);
    return cv::Point(left + static_cast<int>(availability_pct / 100 * (width - left - right)),
                     height - bottom - static_cast<int>(y));
  };
  const cv::Scalar black(0, 0, 0), grey(200, 200, 200);
  for (int x = 0; x <= 100; x += 20) {
    cv::line(image, to_px(x, 0), to_px(x, 20), grey, 1);
    cv::putText(image, std::to_string(x) + "%", to_px(x, 0) + cv::Point(-14, 20),
                cv::FONT_HERSHEY_SIMPLEX, 0.4, black, 1, cv::LINE_AA);
  }
  for (int y = 0; y <= 20; y += 5) {
    cv::line(image, to_px(0, y), to_px(100, y), grey, 1);
    cv::putText(image, std::to_string(y) + "%", to_px(0, y) + cv::Point(-40, 4),
                cv::FONT_HERSHEY_SIMPLEX, 0.4, black, 1, cv::LINE_AA);
  }
  cv::putText(image, "False-fix rate against availability as min_confidence moves (default preset)",
              {left - 40, 28}, cv::FONT_HERSHEY_SIMPLEX, 0.5, black, 1, cv::LINE_AA);
  cv::putText(image, "availability (fixes reported / frames)", {left + 180, height - 18},
              cv::FONT_HERSHEY_SIMPLEX, 0.45, black, 1, cv::LINE_AA);
  const cv::Scalar colours[] = {{40, 40, 220}, {200, 120, 0}, {40, 160, 40}};
  int c = 0;
  for (const auto& [name, pool] : classes) {
    const cv::Scalar colour = colours[c % 3];
    std::vector<cv::Point> curve;
    for (int step = 0; step <= 100; ++step) {
      const double t = step / 100.0;
      const Kept k = KeptAt(pool, t);
      if (k.kept == 0 || pool.frames == 0) continue;
      const cv::Point p =
          to_px(100.0 * k.kept / pool.frames, 100.0 * k.false_fixes / k.kept);
      curve.push_back(p);
      if (std::abs(t - IntegrityOptions().min_confidence) < 1e-9) {
        cv::circle(image, p, 5, colour, 2, cv::LINE_AA);
      }
    }
    cv::polylines(image, curve, false, colour, 2, cv::LINE_AA);
    cv::putText(image, name, {width - 170, top + 20 + 20 * c}, cv::FONT_HERSHEY_SIMPLEX, 0.5,
                colour, 1, cv::LINE_AA);
    ++c;
  }
  cv::putText(image, "o: the default threshold", {width - 170, top + 20 + 20 * c},
              cv::FONT_HERSHEY_SIMPLEX, 0.45, black, 1, cv::LINE_AA);
  cv::imwrite(path, image);
}

}  // namespace glvl::bench
