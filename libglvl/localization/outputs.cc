#include "libglvl/localization/outputs.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "libglvl/util/check.h"

namespace glvl {
namespace {

// A CSV field: quoted when it holds a comma, a quote or a newline.
std::string CsvField(const std::string& text) {
  if (text.find_first_of(",\"\n") == std::string::npos) return text;
  std::string quoted = "\"";
  for (char c : text) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
}

std::string JsonString(const std::string& text) {
  std::string out = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) < 0x20) continue;
    out += c;
  }
  return out + "\"";
}

std::ofstream OpenOrThrow(const std::string& path) {
  std::ofstream out(path);
  GLVL_CHECK_IO(out.good(), "cannot write '" << path << "'");
  return out;
}

}  // namespace

void WriteFixesCsv(const std::string& path, const std::vector<FrameResult>& results,
                   bool with_truth) {
  std::ofstream out = OpenOrThrow(path);
  out << "frame,lat,lon,heading_deg,sigma_m,pl_m,confidence,inliers,success,source,reason,"
         "map_lat,map_lon,map_sigma_m,map_status,time_s"
      << (with_truth ? ",error_m,map_error_m" : "") << "\n";
  char buffer[256];
  for (const FrameResult& r : results) {
    const Fix& f = r.fix;
    const Fix& m = r.map_fix;
    // Confidence and inliers are a map fit's: of the reported fix when it comes from the map,
    // of the rejected fit when the integrity check refused it.
    std::string evidence = ",";  // none: the track moved without a map search
    if (r.source == FixSource::kMap || m.rejected) {
      const Fix& fit = r.source == FixSource::kMap ? f : m;
      std::snprintf(buffer, sizeof(buffer), "%.4f,%d", fit.confidence, fit.inliers);
      evidence = buffer;
    } else if (r.map_searched) {
      evidence = "," + std::to_string(m.inliers);
    }
    if (f.success) {
      std::snprintf(buffer, sizeof(buffer), "%.9f,%.9f,%.2f,%.3f,%.3f,", f.lat, f.lon,
                    f.heading_deg, f.sigma_m, f.pl_m);
    } else {
      std::snprintf(buffer, sizeof(buffer), ",,,,,");
    }
    out << CsvField(r.frame) << "," << buffer << evidence << "," << (f.success ? 1 : 0) << ","
        << FixSourceName(r.source) << "," << CsvField(f.reason) << ",";
    if (m.success) {
      std::snprintf(buffer, sizeof(buffer), "%.9f,%.9f,%.3f,", m.lat, m.lon, m.sigma_m);
    } else {
      std::snprintf(buffer, sizeof(buffer), ",,,");
    }
    out << buffer << CsvField(r.map_status) << ",";
    std::snprintf(buffer, sizeof(buffer), "%.4f", f.time_s);
    out << buffer;
    if (with_truth) {
      out << ",";
      if (r.has_truth && f.success) {
        std::snprintf(buffer, sizeof(buffer), "%.3f", r.error_m);
        out << buffer;
      }
      out << ",";
      if (r.map_error_m >= 0) {
        std::snprintf(buffer, sizeof(buffer), "%.3f", r.map_error_m);
        out << buffer;
      }
    }
    out << "\n";
  }
  GLVL_CHECK_IO(out.good(), "error writing '" << path << "'");
}

void WriteTrackGeoJson(const std::string& path, const std::vector<FrameResult>& results) {
  std::ofstream out = OpenOrThrow(path);
  char buffer[256];
  out << "{\"type\": \"FeatureCollection\", \"features\": [";
  bool first = true;
  std::string line;
  for (const FrameResult& r : results) {
    if (!r.fix.success) continue;
    std::snprintf(buffer, sizeof(buffer), "[%.9f, %.9f]", r.fix.lon, r.fix.lat);
    line += (line.empty() ? "" : ", ") + std::string(buffer);
    out << (first ? "\n" : ",\n")
        << "  {\"type\": \"Feature\", \"geometry\": {\"type\": \"Point\", "
        << "\"coordinates\": " << buffer
        << "}, \"properties\": {\"frame\": " << JsonString(r.frame);
    std::snprintf(buffer, sizeof(buffer),
                  ", \"heading_deg\": %.2f, \"sigma_m\": %.3f, \"pl_m\": %.3f, "
                  "\"confidence\": %.4f, \"inliers\": %d",
                  r.fix.heading_deg, r.fix.sigma_m, r.fix.pl_m, r.fix.confidence, r.fix.inliers);
    out << buffer << ", \"source\": " << JsonString(FixSourceName(r.source));
    if (r.has_truth) {
      std::snprintf(buffer, sizeof(buffer), ", \"error_m\": %.3f", r.error_m);
      out << buffer;
    }
    out << "}}";
    first = false;
  }
  if (!line.empty()) {
    out << (first ? "\n" : ",\n")
        << "  {\"type\": \"Feature\", \"geometry\": {\"type\": \"LineString\", \"coordinates\": ["
        << line << "]}, \"properties\": {\"name\": \"track\"}}";
    first = false;
  }
  // Tracked: each frame's own map fix, where it is not the reported point itself.
  for (const FrameResult& r : results) {
    const Fix& m = r.map_fix;
    if (!m.success || (r.fix.success && m.lat == r.fix.lat && m.lon == r.fix.lon)) continue;
    std::snprintf(buffer, sizeof(buffer), "[%.9f, %.9f]", m.lon, m.lat);
    out << (first ? "\n" : ",\n")
        << "  {\"type\": \"Feature\", \"geometry\": {\"type\": \"Point\", \"coordinates\": "
        << buffer << "}, \"properties\": {\"frame\": " << JsonString(r.frame)
        << ", \"kind\": \"map_fix\", \"map_status\": " << JsonString(r.map_status);
    std::snprintf(buffer, sizeof(buffer), ", \"sigma_m\": %.3f, \"confidence\": %.4f}}",
                  m.sigma_m, m.confidence);
    out << buffer;
    first = false;
  }
  out << "\n]}\n";
  GLVL_CHECK_IO(out.good(), "error writing '" << path << "'");
}

void WriteTrackPlot(const std::string& path, const GeoMap& map,
                    const std::vector<FrameResult>& results,
                    const std::map<std::string, LatLon>& truth, int max_size) {
  const double scale =
      std::min(1.0, static_cast<double>(max_size) / std::max(map.width(), map.height()));
  // Small maps are enlarged so that markers stay readable.
  const double zoom = std::max(scale, 600.0 / std::max(map.width(), map.height()));
  const cv::Size size(std::max(1, static_cast<int>(map.width() * scale)),
                      std::max(1, static_cast<int>(map.height() * scale)));
  MapPatch patch = map.Read({0, 0, map.width(), map.height()}, size);
  cv::Mat canvas = patch.image;
  if (canvas.channels() == 1) cv::cvtColor(canvas, canvas, cv::COLOR_GRAY2BGR);
  canvas.setTo(cv::Scalar(40, 40, 40), patch.mask == 0);
  if (zoom > scale)
    cv::resize(canvas, canvas, cv::Size(), zoom / scale, zoom / scale, cv::INTER_CUBIC);
  const auto to_canvas = [&](const LatLon& p) {
    const cv::Point2d px = map.Wgs84ToPixel(p);
    return cv::Point(cvRound((px.x + 0.5) * zoom - 0.5), cvRound((px.y + 0.5) * zoom - 0.5));
  };
  const double px_per_m = zoom / map.meters_per_pixel();
  const cv::Scalar red(40, 40, 230), green(60, 200, 60), yellow(0, 220, 255), blue(230, 120, 30);
  std::vector<cv::Point> truth_line, fix_line;
  for (const FrameResult& r : results) {
    const auto t = truth.find(r.frame);
    if (t != truth.end()) truth_line.push_back(to_canvas(t->second));
    if (r.fix.success) fix_line.push_back(to_canvas({r.fix.lat, r.fix.lon}));
  }
  if (truth_line.size() > 1) cv::polylines(canvas, truth_line, false, green, 2, cv::LINE_AA);
  if (fix_line.size() > 1) cv::polylines(canvas, fix_line, false, red, 1, cv::LINE_AA);
  bool map_fixes_drawn = false;
  for (const FrameResult& r : results) {
    const auto t = truth.find(r.frame);
    if (r.fix.success) {
      const cv::Point p = to_canvas({r.fix.lat, r.fix.lon});
      if (t != truth.end()) cv::line(canvas, to_canvas(t->second), p, yellow, 1, cv::LINE_AA);
      cv::circle(canvas, p, std::max(2, cvRound(r.fix.sigma_m * px_per_m)), red, 1, cv::LINE_AA);
      cv::circle(canvas, p, 3, red, -1, cv::LINE_AA);
    }
    if (t != truth.end()) cv::circle(canvas, to_canvas(t->second), 3, green, -1, cv::LINE_AA);
    // Tracked: the frame's own map fix, where the track did not report it as it is.
    const Fix& m = r.map_fix;
    if (m.success && !(r.fix.success && m.lat == r.fix.lat && m.lon == r.fix.lon)) {
      map_fixes_drawn = true;
      cv::drawMarker(canvas, to_canvas({m.lat, m.lon}), blue, cv::MARKER_TILTED_CROSS, 9, 1,
                     cv::LINE_AA);
    }
  }
  const std::string legend = std::string("green: truth   red: fix with 1-sigma circle") +
                             (map_fixes_drawn ? "   blue x: the frame's own map fix" : "");
  cv::putText(canvas, legend, {10, 22}, cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(255, 255, 255),
              2, cv::LINE_AA);
  cv::putText(canvas, legend, {10, 22}, cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(20, 20, 20), 1,
              cv::LINE_AA);
  GLVL_CHECK_IO(cv::imwrite(path, canvas), "cannot write '" << path << "'");
}

}  // namespace glvl
