#include "bench/plots.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "bench/report_util.h"
#include "libglvl/util/check.h"

namespace glvl::bench {
namespace {

const cv::Scalar kBlack(0, 0, 0), kGrey(200, 200, 200), kDarkGrey(110, 110, 110);

cv::Scalar MethodColour(const std::string& method) {
  static const std::map<std::string, cv::Scalar> colours = {{"sift", {200, 90, 20}},
                                                            {"orb", {20, 140, 240}},
                                                            {"sift-exhaustive", {60, 160, 40}},
                                                            {"orb-exhaustive", {160, 60, 150}},
                                                            {"naive-sift", {40, 40, 220}},
                                                            {"naive-sift-flann", {130, 130, 250}},
                                                            {"sift-no-altitude", {90, 90, 90}},
                                                            {"dnn-glvl", {0, 150, 210}},
                                                            {"dnn-glvl-separate", {110, 200, 240}},
                                                            {"dnn-glvl-sift", {140, 40, 40}},
                                                            {"dnn-xfeat", {170, 170, 0}},
                                                            {"vlad-glvl", {0, 190, 110}},
                                                            {"glvl-xfeat", {200, 0, 200}},
                                                            {"xfeat-fine", {90, 50, 0}},
                                                            {"xfeat-lightglue", {0, 0, 160}},
                                                            {"xfeat-lightglue-no-heading",
                                                             {120, 120, 255}},
                                                            {"dnn-xfeat-no-heading",
                                                             {210, 210, 90}}};
  const auto it = colours.find(method);
  return it == colours.end() ? kBlack : it->second;
}

void Text(cv::Mat& image, const std::string& text, cv::Point at, double scale = 0.45,
          const cv::Scalar& colour = kBlack, int thickness = 1) {
  cv::putText(image, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, thickness, cv::LINE_AA);
}

// A plot area with logarithmic y (and optionally x) axes.
struct Axes {
  cv::Rect area;
  double x0, x1, y0, y1;  // data range (log10 when the axis is logarithmic)
  bool log_x = false;
  cv::Point Map(double x, double y) const {
    const double lx = log_x ? std::log10(x) : x;
    const double ly = std::log10(std::max(y, std::pow(10.0, y0)));
    return {
        area.x + static_cast<int>(std::lround((lx - x0) / (x1 - x0) * area.width)),
        area.y + area.height - static_cast<int>(std::lround((ly - y0) / (y1 - y0) * area.height))};
  }
  void DrawYGrid(cv::Mat& image, const std::vector<double>& ticks, const std::string& unit) const {
    for (double tick : ticks) {
      const int y = Map(x0 == x1 ? 0 : (log_x ? std::pow(10.0, x0) : x0), tick).y;
      cv::line(image, {area.x, y}, {area.x + area.width, y}, kGrey, 1, cv::LINE_AA);
      std::ostringstream label;
      label << tick << unit;
      Text(image, label.str(), {area.x - 62, y + 5}, 0.4, kDarkGrey);
    }
    cv::rectangle(image, area, kDarkGrey, 1);
  }
};

}  // namespace

void WriteErrorPlot(const std::string& path, const std::vector<Scene>& scenes,
                    const std::vector<RowResult>& rows) {
  std::vector<const Scene*> panels;
  for (const Scene& scene : scenes) {
    if (!IsScaling(scene) && FindRow(rows, scene.name, "sift")) panels.push_back(&scene);
  }
  if (panels.empty()) return;
  const int width = 1100, panel_height = 300, top = 44;
  cv::Mat image(top + panel_height * static_cast<int>(panels.size()) + 10, width, CV_8UC3,
                cv::Scalar::all(255));
  Text(image, "Localization error per frame against the frame-centre truth (log scale)", {70, 28},
       0.6);
  for (std::size_t p = 0; p < panels.size(); ++p) {
    const Scene& scene = *panels[p];
    // Frame positions: the frame order of the row with the most frames.
    std::map<std::string, int> order;
    int total = 0;
    std::vector<const RowResult*> scene_rows;
    for (const RowResult& row : rows) {
      if (row.scene != scene.name) continue;
      scene_rows.push_back(&row);
      if (static_cast<int>(row.records.size()) > total) {
        total = static_cast<int>(row.records.size());
        order.clear();
        for (int i = 0; i < total; ++i) order[row.records[i].frame] = i;
      }
    }
    const int panel_top = top + static_cast<int>(p) * panel_height;
    Text(image, scene.name + " (" + std::to_string(total) + " frames, by frame index)",
         {70, panel_top + 20}, 0.5);
    // The band above the axes holds one row of "no fix" crosses per method.
    const int band = 12 * static_cast<int>(scene_rows.size()) + 6;
    Axes axes;
    axes.area = cv::Rect(70, panel_top + 30 + band, width - 300, panel_height - 70 - band);
    axes.x0 = -0.5;
    axes.x1 = std::max(1, total) - 0.5;
    axes.y0 = -2;  // 0.01 m
    axes.y1 = 3;   // 1000 m
    axes.DrawYGrid(image, {0.01, 0.1, 1, 10, 100, 1000}, " m");
    cv::rectangle(image, cv::Rect(axes.area.x, panel_top + 30, axes.area.width, band), kGrey, 1);
    Text(image, "no fix", {axes.area.x - 62, panel_top + 30 + band / 2 + 5}, 0.4, kDarkGrey);
    const int five = axes.Map(0, 5).y;
    const cv::Scalar pink(120, 120, 255);
    cv::line(image, {axes.area.x, five}, {axes.area.x + axes.area.width, five}, pink, 1,
             cv::LINE_AA);
    Text(image, "5 m", {axes.area.x + axes.area.width + 4, five + 4}, 0.4, pink);
    for (std::size_t m = 0; m < scene_rows.size(); ++m) {
      const RowResult& row = *scene_rows[m];
      const cv::Scalar colour = MethodColour(row.method);
      const bool full = row.records.size() == static_cast<std::size_t>(total);
      cv::Point previous(-1, -1);
      for (const FrameRecord& r : row.records) {
        const int index = order.count(r.frame) ? order[r.frame] : 0;
        const cv::Point at = axes.Map(index, std::min(std::max(r.error_m, 0.01), 999.0));
        if (!r.success) {
          cv::drawMarker(image, {at.x, panel_top + 30 + 9 + 12 * static_cast<int>(m)}, colour,
                         cv::MARKER_TILTED_CROSS, 8, 2, cv::LINE_AA);
          previous = {-1, -1};
          continue;
        }
        if (previous.x >= 0 && full) cv::line(image, previous, at, colour, 1, cv::LINE_AA);
        cv::circle(image, at, full ? 3 : 4, colour, full ? cv::FILLED : 2, cv::LINE_AA);
        previous = at;
      }
      // The key runs down the panel's right from the top of the "no fix" band, so that a dozen
      // methods fit.
      const int spacing = std::min(18, (panel_height - 50) / static_cast<int>(scene_rows.size()));
      const cv::Point key(width - 215, panel_top + 40 + spacing * static_cast<int>(m));
      cv::circle(image, key, 4, colour, full ? cv::FILLED : 2, cv::LINE_AA);
      Text(image, row.method + (full ? "" : " (" + std::to_string(row.frames) + " frames)"),
           {key.x + 10, key.y + 5}, 0.42);
    }
  }
  cv::imwrite(path, image);
}

void WriteScalingPlot(const std::string& path, const std::vector<Scene>& scenes,
                      const std::vector<RowResult>& rows) {
  std::vector<const RowResult*> series[2];
  const char* methods[2] = {"sift", "sift-exhaustive"};
  double max_time = 0.01, min_time = 10, max_area = 0, min_area = 1e9;
  for (int m = 0; m < 2; ++m) {
    for (const Scene& scene : scenes) {
      if (!IsScaling(scene)) continue;
      const RowResult* row = FindRow(rows, scene.name, methods[m]);
      if (!row) continue;
      series[m].push_back(row);
      max_time = std::max(max_time, row->summary.median_time_s);
      min_time = std::min(min_time, row->summary.median_time_s);
      max_area = std::max(max_area, row->map_area_km2);
      min_area = std::min(min_area, row->map_area_km2);
    }
  }
  if (series[0].empty() && series[1].empty()) return;
  cv::Mat image(520, 820, CV_8UC3, cv::Scalar::all(255));
  Text(image, "Median time per frame vs map area (turku 1 m/px and its mosaics)", {70, 28}, 0.6);
  Axes axes;
  axes.area = cv::Rect(90, 60, 560, 390);
  axes.log_x = true;
  axes.x0 = std::floor(std::log10(min_area) * 2) / 2 - 0.15;
  axes.x1 = std::ceil(std::log10(max_area) * 2) / 2 + 0.15;
  axes.y0 = std::floor(std::log10(min_time));
  axes.y1 = std::ceil(std::log10(max_time));
  if (axes.y1 - axes.y0 < 2) axes.y1 = axes.y0 + 2;
  std::vector<double> ticks;
  for (int e = static_cast<int>(axes.y0); e <= static_cast<int>(axes.y1); ++e) {
    ticks.push_back(std::pow(10.0, e));
  }
  axes.DrawYGrid(image, ticks, " s");
  for (const RowResult* row : series[0].empty() ? series[1] : series[0]) {
    const int x = axes.Map(row->map_area_km2, ticks.front()).x;
    cv::line(image, {x, axes.area.y}, {x, axes.area.y + axes.area.height}, kGrey, 1);
    Text(image, Fmt(row->map_area_km2, row->map_area_km2 < 10 ? 2 : 1),
         {x - 16, axes.area.y + axes.area.height + 18}, 0.4, kDarkGrey);
  }
  Text(image, "map area, km^2 (log)", {axes.area.x + 200, axes.area.y + axes.area.height + 42},
       0.45, kDarkGrey);
  for (int m = 0; m < 2; ++m) {
    const cv::Scalar colour = MethodColour(methods[m]);
    cv::Point previous(-1, -1);
    for (const RowResult* row : series[m]) {
      const cv::Point at = axes.Map(row->map_area_km2, row->summary.median_time_s);
      if (previous.x >= 0) cv::line(image, previous, at, colour, 2, cv::LINE_AA);
      cv::circle(image, at, 4, colour, cv::FILLED, cv::LINE_AA);
      const std::string label = Seconds(row->summary.median_time_s) + " s";
      const cv::Point where(at.x + 8, at.y + (m == 0 ? 18 : -10));
      Text(image, label, where, 0.42, cv::Scalar::all(255), 4);  // a halo over the grid
      Text(image, label, where, 0.42, colour);
      previous = at;
    }
    const cv::Point key(axes.area.x + axes.area.width + 20, axes.area.y + 20 + 22 * m);
    cv::circle(image, key, 5, colour, cv::FILLED, cv::LINE_AA);
    Text(image, m == 0 ? "retrieval (sift)" : "exhaustive (sift)", {key.x + 10, key.y + 5}, 0.45);
  }
  cv::imwrite(path, image);
}

// The matcher table as curves: per pair set, the share of pairs whose corner error is at most x
// (log x from 1 to 100 px), one line per method.
void WriteMatcherPlot(const std::string& path, const std::vector<PairSet>& sets,
                      const std::vector<MatcherRow>& rows) {
  if (rows.empty() || sets.empty()) return;
  const int panel_width = 520, height = 420, left = 70;
  cv::Mat image(height, left + panel_width * static_cast<int>(sets.size()) + 200, CV_8UC3,
                cv::Scalar::all(255));
  Text(image, "Matcher level: share of pairs with corner error <= x (log x)", {left, 28}, 0.6);
  for (std::size_t p = 0; p < sets.size(); ++p) {
    const cv::Rect area(left + static_cast<int>(p) * panel_width, 60, panel_width - 60, 300);
    cv::rectangle(image, area, kDarkGrey, 1);
    Text(image, sets[p].name + " (" + std::to_string(sets[p].pairs.size()) + " pairs)",
         {area.x, area.y - 8}, 0.5);
    const auto x_of = [&](double px) {
      return area.x + static_cast<int>(std::lround(std::log10(px) / 2.0 * area.width));
    };
    const auto y_of = [&](double share) {
      return area.y + area.height - static_cast<int>(std::lround(share * area.height));
    };
    for (double tick : {1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0}) {
      const int x = x_of(tick);
      cv::line(image, {x, area.y}, {x, area.y + area.height}, kGrey, 1);
      Text(image, Fmt(tick, 0), {x - 8, area.y + area.height + 16}, 0.4, kDarkGrey);
    }
    for (int share = 0; share <= 100; share += 25) {
      const int y = y_of(share / 100.0);
      cv::line(image, {area.x, y}, {area.x + area.width, y}, kGrey, 1);
      if (p == 0) Text(image, std::to_string(share) + "%", {area.x - 45, y + 5}, 0.4, kDarkGrey);
    }
    Text(image, "corner error (px)", {area.x + area.width / 2 - 60, area.y + area.height + 36},
         0.45, kDarkGrey);
    int key = 0;
    for (const MatcherRow& row : rows) {
      if (row.set != sets[p].name || row.corner_errors_px.empty()) continue;
      std::vector<double> errors = row.corner_errors_px;
      std::sort(errors.begin(), errors.end());
      const cv::Scalar colour = MethodColour(row.method);
      cv::Point previous(-1, -1);
      for (int i = 0; i <= 200; ++i) {
        const double px = std::pow(10.0, i / 100.0);
        const double share =
            static_cast<double>(std::upper_bound(errors.begin(), errors.end(), px) -
                                errors.begin()) /
            errors.size();
        const cv::Point at(x_of(px), y_of(share));
        if (previous.x >= 0) cv::line(image, previous, at, colour, 2, cv::LINE_AA);
        previous = at;
      }
      if (p + 1 == sets.size()) {
        const cv::Point where(area.x + area.width + 20, area.y + 10 + 18 * key);
        cv::line(image, where, where + cv::Point(20, 0), colour, 2, cv::LINE_AA);
        Text(image, row.method, where + cv::Point(26, 5), 0.42);
      }
      ++key;
    }
  }
  cv::imwrite(path, image);
}

}  // namespace glvl::bench
