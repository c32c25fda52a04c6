// localization layer: Localizer, Fix, presets, scoring and run outputs.
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>

#include "common.h"
#include "libglvl/camera/camera.h"
#include "libglvl/camera/frame_meta.h"
#include "libglvl/localization/evaluation.h"
#include "libglvl/tracking/flight.h"
#include "libglvl/localization/localizer.h"
#include "libglvl/localization/outputs.h"
#include "libglvl/localization/presets.h"
#include "libglvl/util/check.h"
#include "libglvl/util/strings.h"

namespace glvl::python {
namespace {

namespace fs = std::filesystem;
using namespace pybind11::literals;
using ReleaseGil = py::call_guard<py::gil_scoped_release>;

bool IsPathLike(const py::handle& object) {
  return py::isinstance(object, py::module_::import("os").attr("PathLike"));
}

std::string PathString(const py::handle& object) {
  return py::str(py::module_::import("os").attr("fspath")(object));
}

bool IsPreset(const std::string& name) {
  for (const PresetInfo& preset : Presets()) {
    if (preset.name == name) return true;
  }
  return false;
}

// What Localizer and resolve_config take: None (the default preset), a dict (a config, merged
// over its `preset` key or the default preset), a preset name, or the path of a YAML or JSON
// file. A string is a preset name when it is one, a path when it names a file or ends in .yaml,
// .yml or .json or contains a '/'; otherwise it is taken as a preset name, so that a typo gets
// the list of presets. `preset` picks the base preset as glvl-localize's --preset does.
Config ResolvePythonConfig(const py::object& config, std::optional<std::string> preset) {
  std::string preset_name = preset.value_or("");
  Config user;
  if (config.is_none()) {
  } else if (py::isinstance<py::dict>(config)) {
    user = ConfigFromPython(config);
  } else if (IsPathLike(config)) {
    user = Config::Load(PathString(config));
  } else if (py::isinstance<py::str>(config)) {
    const std::string text = config.cast<std::string>();
    const bool path =
        !IsPreset(text) &&
        (fs::exists(text) || EndsWithNoCase(text, ".yaml") || EndsWithNoCase(text, ".yml") ||
         EndsWithNoCase(text, ".json") || text.find('/') != std::string::npos);
    if (path) {
      user = Config::Load(text);
    } else {
      GLVL_CHECK_ARG(preset_name.empty() || preset_name == text,
                     "config names the preset '" << text << "' but preset='" << preset_name
                                                 << "' was given; give one of them");
      preset_name = text;
      Preset(text);  // ValueError listing the presets when unknown
    }
  } else {
    throw py::type_error("config must be None, a dict, a preset name or a config file path, got " +
                         std::string(py::str(py::type::handle_of(config).attr("__name__"))));
  }
  return ResolveConfig(user, preset_name);
}

// A progress callback that calls a Python function with the GIL held. It keeps a borrowed
// pointer, so copies made while the GIL is released touch no reference count; the caller's
// reference keeps the function alive for the duration of the call.
ProgressCallback PythonProgress(const py::object& callback) {
  if (callback.is_none()) return {};
  PyObject* function = callback.ptr();
  return [function](std::size_t done, std::size_t total) {
    py::gil_scoped_acquire gil;
    py::handle callable(function);
    callable(done, total);
  };
}

std::optional<Camera> OptionalCamera(const py::object& camera) {
  if (camera.is_none()) return std::nullopt;
  return CameraFromPython(camera);
}

std::optional<FrameMeta> OptionalMeta(const py::object& meta) {
  if (meta.is_none()) return std::nullopt;
  return FrameMetaFromPython(meta);
}

// One frame's input from localize()'s, retrieve()'s and describe()'s arguments.
FrameInput FrameFromPython(const py::object& meta, const py::object& camera,
                           const std::string& name) {
  FrameInput input;
  input.name = name;
  input.camera = OptionalCamera(camera);
  if (std::optional<FrameMeta> frame_meta = OptionalMeta(meta)) input.meta = *frame_meta;
  return input;
}

std::map<std::string, LatLon> TruthFromPython(const py::object& truth) {
  if (truth.is_none()) return {};
  if (py::isinstance<py::dict>(truth)) return truth.cast<std::map<std::string, LatLon>>();
  return ReadTruthCsv(PathString(truth));
}

std::vector<FrameResult> LocalizeMany(const Localizer& localizer, const py::object& frames,
                                      const py::object& meta_csv, const py::object& camera,
                                      const py::object& truth_csv, const py::object& output,
                                      const py::object& progress,
                                      std::optional<bool> tracking) {
  // Everything that touches Python first; then the frames with the GIL released.
  Flight flight;
  // The tracking block of a copy (reading marks keys, and several threads may call this).
  Config config = localizer.config().Clone();
  flight.tracking = TrackingOptions::FromConfig(config);
  if (tracking) flight.tracking.enabled = *tracking;
  std::optional<std::string> folder;
  if (py::isinstance<py::str>(frames) || IsPathLike(frames)) {
    folder = PathString(frames);
  } else {
    for (const py::handle item : frames) flight.frames.push_back(PathString(item));
    GLVL_CHECK_ARG(!flight.frames.empty(), "frames: an empty list");
  }
  flight.camera = OptionalCamera(camera);
  if (py::isinstance<py::dict>(meta_csv)) {
    for (const auto& [name, meta] : py::reinterpret_borrow<py::dict>(meta_csv)) {
      flight.metas[py::str(name)] = FrameMetaFromPython(meta);
    }
  } else if (!meta_csv.is_none()) {
    flight.metas = ReadFrameMetaCsv(PathString(meta_csv));
  }
  const std::map<std::string, LatLon> truth = TruthFromPython(truth_csv);
  const std::optional<fs::path> out =
      output.is_none() ? std::nullopt : std::optional<fs::path>(PathString(output));
  const ProgressCallback report = PythonProgress(progress);

  py::gil_scoped_release release;
  if (folder) flight.frames = ListFrames(*folder);
  if (out) {
    fs::create_directories(*out);
    localizer.config().Save((*out / "config.yaml").string());
  }
  std::vector<FrameResult> results = LocalizeFlight(localizer, flight, report);
  if (out) {
    WriteRunOutputs(out->string(), localizer, truth, &results);
  } else {
    ScoreResults(truth, &results);
  }
  return results;
}

std::string Format(const char* format, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), format, value);
  return buffer;
}

py::dict EvidenceToDict(const FixEvidence& e) {
  return py::dict("log10_nfa"_a = e.log10_nfa, "inlier_ratio"_a = e.inlier_ratio,
                  "inlier_spread"_a = e.inlier_spread, "anisotropy"_a = e.anisotropy,
                  "scale_ratio"_a = e.scale_ratio, "runner_up_inliers"_a = e.runner_up_inliers,
                  "screen_inliers"_a = e.screen_inliers,
                  "screen_runner_up_inliers"_a = e.screen_runner_up_inliers);
}

py::dict FixToDict(const Fix& f) {
  py::list rows;
  for (int r = 0; r < 3; ++r) {
    rows.append(
        py::make_tuple(f.map_from_frame(r, 0), f.map_from_frame(r, 1), f.map_from_frame(r, 2)));
  }
  return py::dict("success"_a = f.success, "rejected"_a = f.rejected, "reason"_a = f.reason,
                  "lat"_a = f.lat, "lon"_a = f.lon, "heading_deg"_a = f.heading_deg,
                  "sigma_m"_a = f.sigma_m, "pl_m"_a = f.pl_m, "confidence"_a = f.confidence,
                  "inliers"_a = f.inliers,
                  "matches"_a = f.matches, "patch"_a = f.patch,
                  "retrieval_score"_a = f.retrieval_score,
                  "candidates_tried"_a = f.candidates_tried, "frame_mpp"_a = f.frame_mpp,
                  "map_from_frame"_a = py::list(rows), "evidence"_a = EvidenceToDict(f.evidence),
                  "time_s"_a = f.time_s);
}

std::string FixRepr(const Fix& f) {
  if (!f.success) {
    return "Fix(success=False, reason=" + std::string(py::repr(py::str(f.reason))) + ")";
  }
  return "Fix(lat=" + Format("%.9f", f.lat) + ", lon=" + Format("%.9f", f.lon) +
         ", heading_deg=" + Format("%.2f", f.heading_deg) +
         ", sigma_m=" + Format("%.3f", f.sigma_m) + ", pl_m=" + Format("%.3f", f.pl_m) +
         ", confidence=" + Format("%.4f", f.confidence) + ", inliers=" + std::to_string(f.inliers) +
         ")";
}

py::dict SummaryToDict(const Summary& s) {
  return py::dict("frames"_a = s.frames, "localized"_a = s.localized, "ale_m"_a = s.ale_m,
                  "median_m"_a = s.median_m, "p90_m"_a = s.p90_m,
                  "within_5m_pct"_a = s.within_5m_pct, "within_10m_pct"_a = s.within_10m_pct,
                  "within_sigma_pct"_a = s.within_sigma_pct, "within_pl_pct"_a = s.within_pl_pct,
                  "false_fixes"_a = s.false_fixes, "rejected"_a = s.rejected,
                  "map_fixes"_a = s.map_fixes, "from_map"_a = s.from_map,
                  "from_odometry"_a = s.from_odometry, "from_predicted"_a = s.from_predicted,
                  "gated"_a = s.gated,
                  "median_time_s"_a = s.median_time_s,
                  "mean_time_s"_a = s.mean_time_s, "index_time_s"_a = s.index_time_s);
}

// Localizer's read-only properties: its map, config and index.
void DefLocalizerProperties(py::class_<Localizer>& localizer) {
  localizer
      .def_property_readonly("map", &Localizer::map)
      .def_property_readonly(
          "config", [](const Localizer& l) { return DictFromConfig(l.config()); },
          "The fully resolved config, every default filled in.")
      .def_property_readonly(
          "config_yaml", [](const Localizer& l) { return l.config().ToYaml(); },
          "The same as YAML (what glvl-localize writes to config.yaml).")
      .def_property_readonly("index_loaded", &Localizer::index_loaded,
                             "True when the index was loaded from index_path rather than built.")
      .def_property_readonly("index_rebuild_reason", &Localizer::index_rebuild_reason,
                             "Why an existing index file was rebuilt and replaced; '' when none "
                             "was.")
      .def_property_readonly("index_build_seconds",
                             [](const Localizer& l) { return l.index().build_seconds(); })
      .def_property_readonly(
          "index_resolution_m", [](const Localizer& l) { return l.index().resolution_m(); },
          "Metres per pixel the map patches were indexed at.")
      .def_property_readonly(
          "patches",
          [](const Localizer& l) {
            std::vector<Patch> patches;
            for (const PatchIndex::Entry& entry : l.index().entries()) {
              patches.push_back(entry.patch);
            }
            return patches;
          },
          "The indexed patches; Fix.patch indexes this list.");
}

// FixEvidence and Fix: one frame's answer.
void BindFix(py::module_& m) {
  py::class_<FixEvidence>(m, "FixEvidence",
                          "What a fix rests on: the measures an integrity check weighs.")
      .def(py::init<>())
      .def_readwrite("log10_nfa", &FixEvidence::log10_nfa,
                     "A-contrario significance of the homography (below 0: meaningful).")
      .def_readwrite("inlier_ratio", &FixEvidence::inlier_ratio, "Inliers / tentative matches.")
      .def_readwrite("inlier_spread", &FixEvidence::inlier_spread,
                     "Area of the inliers' convex hull over the frame's, [0, 1].")
      .def_readwrite("anisotropy", &FixEvidence::anisotropy,
                     "Singular-value ratio of the homography's Jacobian at the frame centre.")
      .def_readwrite("scale_ratio", &FixEvidence::scale_ratio,
                     "Implied ground scale over the one from altitude (0: unknown).")
      .def_readwrite("runner_up_inliers", &FixEvidence::runner_up_inliers,
                     "Most inliers of a fit placing the frame elsewhere (over 10 m away).")
      .def_readwrite("screen_inliers", &FixEvidence::screen_inliers,
                     "The screen's inliers at this place (screening presets).")
      .def_readwrite("screen_runner_up_inliers", &FixEvidence::screen_runner_up_inliers,
                     "The screen's most inliers elsewhere.")
      .def("to_dict", &EvidenceToDict);

  py::class_<Fix>(m, "Fix",
                  "The localizer's answer for one frame. success is False, with a reason, when "
                  "there is no position (an expected outcome, not an error).")
      .def(py::init<>())
      .def_readwrite("success", &Fix::success)
      .def_readwrite("rejected", &Fix::rejected,
                     "True when the integrity check rejected a fit (confidence below "
                     "integrity.min_confidence); its fields then describe that fit, not a "
                     "position to use.")
      .def_readwrite("reason", &Fix::reason, "Why there is no fix, when success is False.")
      .def_readwrite("lat", &Fix::lat,
                     "WGS 84 latitude of the ground point at the frame centre, degrees.")
      .def_readwrite("lon", &Fix::lon, "WGS 84 longitude, degrees.")
      .def_readwrite("heading_deg", &Fix::heading_deg,
                     "Direction of the image's up edge, degrees clockwise from north, [0, 360).")
      .def_readwrite("sigma_m", &Fix::sigma_m,
                     "1-sigma position uncertainty: 68% radius in metres (fit and map accuracy).")
      .def_readwrite("pl_m", &Fix::pl_m,
                     "Protection level: the error exceeds it with probability at most "
                     "integrity.risk (1e-3).")
      .def_readwrite("confidence", &Fix::confidence,
                     "Probability that the fix is within 5 m, from its evidence.")
      .def_readwrite("inliers", &Fix::inliers, "Homography inliers of the chosen patch.")
      .def_readwrite("matches", &Fix::matches, "Tentative matches with that patch.")
      .def_readwrite("patch", &Fix::patch, "Index of the chosen patch (Localizer.patches).")
      .def_readwrite("retrieval_score", &Fix::retrieval_score,
                     "Its global-descriptor similarity (0 for exhaustive retrieval).")
      .def_readwrite("candidates_tried", &Fix::candidates_tried)
      .def_readwrite("frame_mpp", &Fix::frame_mpp,
                     "Ground metres per frame pixel the match implies.")
      .def_property(
          "map_from_frame", [](const Fix& f) { return NumpyFromMatx33(f.map_from_frame); },
          [](Fix& f, const py::array_t<double, py::array::c_style | py::array::forcecast>& h) {
            GLVL_CHECK_ARG(h.ndim() == 2 && h.shape(0) == 3 && h.shape(1) == 3,
                           "map_from_frame must be 3x3");
            std::copy(h.data(), h.data() + 9, f.map_from_frame.val);
          },
          "3x3 float64 homography from frame pixels to map pixels.")
      .def_readwrite("evidence", &Fix::evidence, "What the fix rests on (FixEvidence).")
      .def_readwrite("time_s", &Fix::time_s, "Wall-clock seconds spent on this frame.")
      .def("to_dict", &FixToDict, "Every field; map_from_frame as three row tuples.")
      .def("__repr__", &FixRepr);
}

// FrameResult: one frame of localize_many.
void BindFrameResult(py::module_& m) {
  py::class_<FrameResult>(m, "FrameResult", "One localized frame of localize_many.")
      .def(py::init([](const std::string& frame, const Fix& fix, bool has_truth, double error_m) {
             FrameResult result;
             result.frame = frame;
             result.fix = result.map_fix = fix;
             result.source = fix.success ? FixSource::kMap : FixSource::kNone;
             result.map_searched = true;
             result.has_truth = has_truth;
             result.error_m = error_m;
             return result;
           }),
           "frame"_a = "", "fix"_a = Fix(), "has_truth"_a = false, "error_m"_a = 0.0,
           "A cold-start result: `fix` is also the map fix.")
      .def_readwrite("frame", &FrameResult::frame, "The frame's file name.")
      .def_readwrite("fix", &FrameResult::fix,
                     "What is reported: the map fix (cold start) or the track's estimate.")
      .def_property_readonly(
          "source", [](const FrameResult& r) { return std::string(FixSourceName(r.source)); },
          "Where fix comes from: 'map', 'odometry', 'predicted', 'prior' or 'none'.")
      .def_readonly("map_searched", &FrameResult::map_searched,
                    "False when tracking did not search the map for this frame.")
      .def_readonly("map_fix", &FrameResult::map_fix,
                    "The frame's map search as Localizer.localize returned it.")
      .def_readonly("map_status", &FrameResult::map_status,
                    "What the track made of the map search: 'used', 'gated: ...', 'not "
                    "searched', 'no fix: ...'; '' for a cold start.")
      .def_readonly("map_error_m", &FrameResult::map_error_m,
                    "map_fix -> truth in metres; -1 without a map fix or truth.")
      .def_readwrite("has_truth", &FrameResult::has_truth, "True when the truth had this frame.")
      .def_readwrite("error_m", &FrameResult::error_m,
                     "Geodesic distance fix -> truth in metres, when has_truth and fix.success.")
      .def_property_readonly(
          "error",
          [](const FrameResult& r) {
            return r.has_truth && r.fix.success ? std::optional<double>(r.error_m) : std::nullopt;
          },
          "error_m, or None when there is no truth or no fix.")
      .def("to_dict",
           [](const FrameResult& r) {
             py::dict dict("frame"_a = r.frame);
             for (const auto& [key, value] : FixToDict(r.fix)) dict[key] = value;
             dict["source"] = FixSourceName(r.source);
             dict["map_searched"] = r.map_searched;
             dict["map_status"] = r.map_status;
             dict["map_fix"] = FixToDict(r.map_fix);
             dict["has_truth"] = r.has_truth;
             dict["error_m"] =
                 r.has_truth && r.fix.success ? py::object(py::float_(r.error_m)) : py::none();
             return dict;
           })
      .def("__repr__", [](const FrameResult& r) {
        std::string text =
            "FrameResult(" + std::string(py::repr(py::str(r.frame))) + ", " + FixRepr(r.fix);
        if (r.has_truth && r.fix.success) text += ", error_m=" + Format("%.3f", r.error_m);
        return text + ")";
      });
}

// Summary: statistics of scored results.
void BindSummary(py::module_& m) {
  py::class_<Summary>(m, "Summary", "Summary statistics of scored results (summarize()).")
      .def_readonly("frames", &Summary::frames)
      .def_readonly("localized", &Summary::localized)
      .def_readonly("ale_m", &Summary::ale_m,
                    "Average localization error over localized frames with truth.")
      .def_readonly("median_m", &Summary::median_m)
      .def_readonly("p90_m", &Summary::p90_m)
      .def_readonly("within_5m_pct", &Summary::within_5m_pct)
      .def_readonly("within_10m_pct", &Summary::within_10m_pct)
      .def_readonly("within_sigma_pct", &Summary::within_sigma_pct,
                    "Of localized frames: error <= sigma_m (honest: about 68).")
      .def_readonly("within_pl_pct", &Summary::within_pl_pct,
                    "Of localized frames: error <= pl_m (honest: 100).")
      .def_readonly("false_fixes", &Summary::false_fixes,
                    "Localized frames off by more than max(5 m, 3 sigma_m).")
      .def_readonly("rejected", &Summary::rejected,
                    "Frames whose fit the integrity check did not trust.")
      .def_readonly("map_fixes", &Summary::map_fixes, "Frames with a trusted map fix.")
      .def_readonly("from_map", &Summary::from_map, "Frames whose position came from the map.")
      .def_readonly("from_odometry", &Summary::from_odometry,
                    "Frames whose position the track moved by frame-to-frame motion.")
      .def_readonly("from_predicted", &Summary::from_predicted,
                    "Frames whose position the track guessed (no motion measured).")
      .def_readonly("gated", &Summary::gated,
                    "Trusted map fixes the track's gate refused as inconsistent with it.")
      .def_readonly("median_time_s", &Summary::median_time_s)
      .def_readonly("mean_time_s", &Summary::mean_time_s)
      .def_readonly("index_time_s", &Summary::index_time_s)
      .def("to_json", &Summary::ToJson, "summary.json's text.")
      .def("to_table", &Summary::ToTable, "The table glvl-localize prints.")
      .def("to_dict", &SummaryToDict)
      .def("__str__", &Summary::ToTable)
      .def("__repr__", [](const Summary& s) {
        return "Summary(frames=" + std::to_string(s.frames) +
               ", localized=" + std::to_string(s.localized) + ", ale_m=" + Format("%.3f", s.ale_m) +
               ")";
      });
}

// Localizer: the pipeline for one map.
void BindLocalizer(py::module_& m) {
  py::class_<Localizer> localizer = py::class_<Localizer>(m, "Localizer",
                        "The two-stage GLVL pipeline for one map: retrieve -> match -> robust "
                        "homography -> refinement -> georeference -> Fix. Construction builds "
                        "the patch index (or loads it from index_path); the GIL is released "
                        "while it builds and while frames are localized, and localize may be "
                        "called from several threads at once.")
      .def(py::init([](const GeoMap& map, const py::object& config,
                       std::optional<std::string> preset, std::optional<fs::path> index_path,
                       const py::object& progress) {
             Config resolved = ResolvePythonConfig(config, std::move(preset));
             TrackingOptions::FromConfig(resolved);  // a bad tracking key fails here, not later
             const ProgressCallback report = PythonProgress(progress);
             py::gil_scoped_release release;
             return std::make_unique<Localizer>(map, resolved,
                                                index_path ? index_path->string() : "", report);
           }),
           "map"_a, "config"_a = py::none(), py::kw_only(), "preset"_a = py::none(),
           "index_path"_a = py::none(), "progress"_a = py::none(),
           "config: None (the default preset), a preset name (glvl.presets()), a YAML/JSON "
           "config file path, or a dict such as {'preset': 'orb', 'detector': {'max_features': "
           "2000}}; a config is merged over its 'preset' key (or `preset`, or the default). "
           "index_path: the patch index is loaded from there when it matches the map and config, "
           "else built and saved there. progress(done, total) is called while the index builds, "
           "each stage counted from 1 (the feature cells detected, then the patches described). "
           "ValueError for a bad config (unknown key, wrong type, unknown plugin or preset), "
           "RuntimeError when a file cannot be read.")
      .def(
          "localize",
          [](const Localizer& localizer, const py::object& image, const py::object& meta,
             const py::object& camera, const std::string& name) {
            const NumpyImage pixels = ImageFromNumpy(image, "image");
            const FrameInput input = FrameFromPython(meta, camera, name);
            py::gil_scoped_release release;
            return localizer.Localize(pixels.mat, input);
          },
          "image"_a, "meta"_a = py::none(), "camera"_a = py::none(), "name"_a = "",
          "Localizes one frame: an HxW gray or HxWx3 BGR uint8 array (OpenCV's order, as "
          "read_image and cv2.imread give; pass rgb[..., ::-1] for RGB). meta: FrameMeta or "
          "dict (altitude, heading, ...); camera: Camera, dict or camera file path. Returns a "
          "Fix; a frame that cannot be localized gives success=False with a reason, never an "
          "exception. ValueError for an array that is not such an image.")
      .def(
          "retrieve",
          [](const Localizer& localizer, const py::object& image, const py::object& meta,
             const py::object& camera, int k) {
            const NumpyImage pixels = ImageFromNumpy(image, "image");
            const FrameInput input = FrameFromPython(meta, camera, "");
            std::vector<Candidate> candidates;
            {
              py::gil_scoped_release release;
              candidates = localizer.Retrieve(pixels.mat, input, k);
            }
            py::list ranked;
            for (const Candidate& c : candidates) ranked.append(py::make_tuple(c.patch, c.score));
            return ranked;
          },
          "image"_a, "meta"_a = py::none(), "camera"_a = py::none(), "k"_a = 10,
          "The retrieval stage alone, as localize() begins: the k best patches for the frame (at "
          "its first scale hypothesis; k <= 0: all), best first, as (patch, score) pairs: "
          "patch indexes Localizer.patches, score is the cosine similarity of the global "
          "descriptors. Empty for a frame localize() rejects before matching. For measuring "
          "retrieval recall.")
      .def(
          "describe",
          [](const Localizer& localizer, const py::object& image, const py::object& meta,
             const py::object& camera) {
            const NumpyImage pixels = ImageFromNumpy(image, "image");
            const FrameInput input = FrameFromPython(meta, camera, "");
            cv::Mat query;
            {
              py::gil_scoped_release release;
              query = localizer.Describe(pixels.mat, input);
            }
            return NumpyFromMat(query.empty() ? cv::Mat(1, 0, CV_32F) : query).attr("ravel")();
          },
          "image"_a, "meta"_a = py::none(), "camera"_a = py::none(),
          "The frame's global descriptor (float32, 1-D), as retrieve() ranks the patches by it; "
          "empty where retrieve() returns none. For studying retrieval offline.")
      .def(
          "localize_file",
          [](const Localizer& localizer, const fs::path& path, const py::object& meta,
             const py::object& camera) {
            const std::optional<Camera> frame_camera = OptionalCamera(camera);
            const std::optional<FrameMeta> frame_meta = OptionalMeta(meta);
            py::gil_scoped_release release;
            return LocalizeFile(localizer, path.string(), frame_camera,
                                frame_meta ? &*frame_meta : nullptr)
                .fix;
          },
          "path"_a, "meta"_a = py::none(), "camera"_a = py::none(),
          "Localizes an image file as glvl-localize run does each frame: read in colour, "
          "FrameMeta from its EXIF/XMP, overridden by the fields set in `meta`.")
      .def("localize_many", &LocalizeMany, "frames"_a, "meta_csv"_a = py::none(),
           "camera"_a = py::none(), "truth_csv"_a = py::none(), "output"_a = py::none(),
           "progress"_a = py::none(), py::kw_only(), "tracking"_a = py::none(),
           "Localizes a folder of frames (.jpg, .jpeg, .png, .tif, .tiff, .bmp, sorted by name) "
           "or a list of image paths, exactly as glvl-localize run does: the frames as a flight "
           "in that order, tracked (the config's tracking block; tracking=False localizes each "
           "cold, as localize_file, for unordered photos), each with its row of meta_csv (a CSV "
           "path or {name: FrameMeta}); camera: Camera, dict or file path; truth_csv (a CSV path "
           "or {name: LatLon}) scores the results. With `output`, writes config.yaml, "
           "fixes.csv, track.geojson, track.png and, with truth, summary.json there. "
           "progress(done, total) is called per frame. Returns the FrameResults in frame order.");
  DefLocalizerProperties(localizer);
}

// Module functions: presets, configs, scoring and the outputs.
void BindLocalizationFunctions(py::module_& m) {
  m.def(
      "presets",
      []() {
        std::vector<std::pair<std::string, std::string>> presets;
        for (const PresetInfo& preset : Presets()) {
          presets.emplace_back(preset.name, preset.description);
        }
        return presets;
      },
      "The named configurations as (name, description), the default first.");
  m.def("default_preset", &DefaultPresetName);
  m.def(
      "preset", [](const std::string& name) { return DictFromConfig(Preset(name)); }, "name"_a,
      "The config of a preset (only what differs from the defaults); ValueError when unknown.");
  m.def(
      "resolve_config",
      [](const py::object& config, std::optional<std::string> preset) {
        return DictFromConfig(ResolvePythonConfig(config, std::move(preset)));
      },
      "config"_a = py::none(), py::kw_only(), "preset"_a = py::none(),
      "The config a Localizer would be built from, before plugin defaults are filled in: the "
      "preset with `config` merged over it (see Localizer).");
  m.def(
      "read_truth_csv", [](const fs::path& path) { return ReadTruthCsv(path.string()); }, "path"_a,
      ReleaseGil(), "Ground truth from a CSV with columns frame, lat, lon: {frame: LatLon}.");
  m.def(
      "score_results",
      [](std::vector<FrameResult> results, const std::map<std::string, LatLon>& truth) {
        ScoreResults(truth, &results);
        return results;
      },
      "results"_a, "truth"_a, "The results with has_truth and error_m filled in from truth.");
  m.def("summarize", &Summarize, "results"_a, "index_time_s"_a = 0.0,
        "Summary statistics of scored results.");
  m.def(
      "write_fixes_csv",
      [](const fs::path& path, const std::vector<FrameResult>& results, bool with_truth) {
        WriteFixesCsv(path.string(), results, with_truth);
      },
      "path"_a, "results"_a, "with_truth"_a, ReleaseGil(),
      "fixes.csv: frame,lat,lon,heading_deg,sigma_m,pl_m,confidence,inliers,success,reason,"
      "time_s[,error_m].");
  m.def(
      "write_track_geojson",
      [](const fs::path& path, const std::vector<FrameResult>& results) {
        WriteTrackGeoJson(path.string(), results);
      },
      "path"_a, "results"_a, ReleaseGil(), "track.geojson: a Point per fix and the track line.");
  m.def(
      "write_track_plot",
      [](const fs::path& path, const GeoMap& map, const std::vector<FrameResult>& results,
         const std::map<std::string, LatLon>& truth,
         int max_size) { WriteTrackPlot(path.string(), map, results, truth, max_size); },
      "path"_a, "map"_a, "results"_a, "truth"_a = std::map<std::string, LatLon>(),
      "max_size"_a = 1200, ReleaseGil(),
      "track.png: the map with the track, 1-sigma circles and the truth.");
}

}  // namespace

void BindLocalization(py::module_& m) {
  BindFix(m);
  BindFrameResult(m);
  BindSummary(m);
  BindLocalizer(m);
  BindLocalizationFunctions(m);
}

}  // namespace glvl::python
