// simulation layer: render flights over a GeoMap with exact truth, to files or in memory.
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <filesystem>
#include <memory>
#include <string>

#include "common.h"
#include "libglvl/simulation/simulator.h"

namespace glvl::python {
namespace {

using namespace pybind11::literals;

// The preset, with the user's config (None, a dict or a YAML/JSON file path) merged over it, as
// glvl-simulate --preset and --config do, read into options (ValueError for an unknown key or an
// invalid value).
SimulationOptions OptionsFromPython(const py::object& config, const std::string& preset) {
  Config resolved = SimulationPreset(preset);
  if (py::isinstance<py::dict>(config)) {
    resolved.Merge(ConfigFromPython(config));
  } else if (!config.is_none()) {
    resolved.Merge(Config::Load(py::str(py::module_::import("os").attr("fspath")(config))));
  }
  return SimulationOptions::FromConfig(resolved);
}

std::string Repr(double value) { return py::repr(py::float_(value)); }

// Python's wrapper of the simulator: an iterator of frames.
struct PySimulator {
  std::unique_ptr<FlightSimulator> simulator;
};

// Truth and report types: CameraPose, SimulationReport, SimulatedFrame.
void BindTruth(py::module_& m) {
  py::class_<CameraPose>(m, "CameraPose",
                         "Where a simulated camera is and how it is turned: the WGS 84 ground "
                         "point below it, its height above the flat ground, and yaw (clockwise "
                         "from north), pitch (-90 = nadir) and roll, degrees.")
      .def(py::init<>())
      .def_readwrite("position", &CameraPose::position)
      .def_readwrite("height_m", &CameraPose::height_m)
      .def_readwrite("yaw_deg", &CameraPose::yaw_deg)
      .def_readwrite("pitch_deg", &CameraPose::pitch_deg)
      .def_readwrite("roll_deg", &CameraPose::roll_deg)
      .def("__repr__", [](const CameraPose& p) {
        return "CameraPose(position=LatLon(lat=" + Repr(p.position.lat) +
               ", lon=" + Repr(p.position.lon) + "), height_m=" + Repr(p.height_m) +
               ", yaw_deg=" + Repr(p.yaw_deg) + ", pitch_deg=" + Repr(p.pitch_deg) +
               ", roll_deg=" + Repr(p.roll_deg) + ")";
      });

  py::class_<SimulationReport>(m, "SimulationReport", "What a simulation did.")
      .def_readonly("frames", &SimulationReport::frames)
      .def_readonly("poses_tried", &SimulationReport::poses_tried)
      .def_readonly("poses_off_map", &SimulationReport::poses_off_map)
      .def_readonly("poses_on_holes", &SimulationReport::poses_on_holes)
      .def_readonly("positions_skipped", &SimulationReport::positions_skipped)
      .def_readonly("path_ended", &SimulationReport::path_ended,
                    "The waypoints path ended before flight.frames.")
      .def_readonly("seconds", &SimulationReport::seconds)
      .def("brief_report", &SimulationReport::BriefReport)
      .def("__repr__",
           [](const SimulationReport& r) { return "SimulationReport(" + r.BriefReport() + ")"; });

  py::class_<SimulatedFrame>(m, "SimulatedFrame", "One rendered frame and its exact truth.")
      .def_readonly("index", &SimulatedFrame::index)
      .def_readonly("name", &SimulatedFrame::name, "'frame_0000.jpg'")
      .def_readonly("pose", &SimulatedFrame::pose, "The truth: the camera's pose.")
      .def_readonly("centre", &SimulatedFrame::centre,
                    "The truth: WGS 84 of the ground point at the frame centre (truth.csv lat, "
                    "lon), what a Fix estimates.")
      .def_readonly("camera_altitude_m", &SimulatedFrame::camera_altitude_m)
      .def_readonly("meta", &SimulatedFrame::meta, "What meta.csv reports for the frame.")
      .def_property_readonly(
          "image", [](const SimulatedFrame& f) { return NumpyFromMat(f.image); },
          "The frame decoded from its JPEG: HxWx3 uint8, BGR (shares the C++ buffer).")
      .def_property_readonly(
          "jpeg",
          [](const SimulatedFrame& f) {
            return py::bytes(reinterpret_cast<const char*>(f.jpeg.data()), f.jpeg.size());
          },
          "The JPEG file's bytes, as Simulate writes them to frames/.")
      .def("__repr__", [](const SimulatedFrame& f) {
        return "SimulatedFrame('" + f.name + "', centre=LatLon(lat=" + Repr(f.centre.lat) +
               ", lon=" + Repr(f.centre.lon) + "))";
      });
}

// FlightSimulator.
void BindSimulator(py::module_& m) {
  py::class_<PySimulator>(m, "FlightSimulator",
                          "A flight over a map, frame by frame in memory: `for frame in "
                          "glvl.FlightSimulator(map, config)`. Same options as simulate(); the "
                          "same map, options and seed give the same frames.")
      .def(py::init([](const GeoMap& map, const py::object& config, const std::string& preset) {
             const SimulationOptions options = OptionsFromPython(config, preset);
             py::gil_scoped_release release;
             return PySimulator{std::make_unique<FlightSimulator>(map, options)};
           }),
           "map"_a, "config"_a = py::none(), py::kw_only(), "preset"_a = "realistic",
           "ValueError for a bad config or a map too small for the footprint at "
           "flight.altitude_max_m (the message names the largest altitude that fits).")
      .def_property_readonly(
          "camera", [](const PySimulator& s) { return s.simulator->camera(); },
          "The frames' intrinsics (camera.yaml).")
      .def_property_readonly(
          "config",
          [](const PySimulator& s) { return DictFromConfig(s.simulator->options().ToConfig()); },
          "The fully resolved options (config.yaml).")
      .def_property_readonly(
          "report", [](const PySimulator& s) { return s.simulator->report(); },
          "What the flight has done so far.")
      .def_property_readonly("area_centre",
                             [](const PySimulator& s) { return s.simulator->area_centre(); })
      .def("__iter__", [](py::object self) { return self; })
      .def(
          "__next__",
          [](PySimulator& s) {
            SimulatedFrame frame;
            bool more = false;
            {
              py::gil_scoped_release release;
              more = s.simulator->Next(&frame);
            }
            if (!more) throw py::stop_iteration();
            return frame;
          },
          "Renders the next frame (the GIL released); StopIteration when flight.frames are done "
          "or the waypoints path ended. RuntimeError when no valid pose was found for too many "
          "path positions.");
}

// Module functions: presets and one-call simulation.
void BindSimulationFunctions(py::module_& m) {
  m.def("simulation_presets", &SimulationPresetNames,
        "Names of the simulation presets: 'clean', 'realistic' (the defaults), 'hard'.");
  m.def(
      "simulation_config",
      [](const py::object& config, const std::string& preset) {
        return DictFromConfig(OptionsFromPython(config, preset).ToConfig());
      },
      "config"_a = py::none(), py::kw_only(), "preset"_a = "realistic",
      "The fully resolved simulation options for a config over a preset (config.yaml's keys).");
  m.def(
      "simulate",
      [](const GeoMap& map, const std::filesystem::path& output, const py::object& config,
         const std::string& preset, const py::object& progress) {
        const SimulationOptions options = OptionsFromPython(config, preset);
        ProgressCallback report;
        if (!progress.is_none()) {
          PyObject* function = progress.ptr();  // borrowed: the caller holds it
          report = [function](std::size_t done, std::size_t total) {
            py::gil_scoped_acquire gil;
            py::handle callable(function);
            callable(done, total);
          };
        }
        py::gil_scoped_release release;
        return Simulate(map, options, output.string(), report);
      },
      "map"_a, "output"_a, "config"_a = py::none(), py::kw_only(), "preset"_a = "realistic",
      "progress"_a = py::none(),
      "Renders a simulated flight over `map` into the folder `output`, as glvl-simulate does: "
      "frames/frame_*.jpg, truth.csv (exact), meta.csv, camera.yaml, config.yaml and, when the "
      "map is degraded, map.tif. config: None, a dict or a YAML/JSON file with blocks camera, "
      "flight, imaging, change, map_degradation, meta and seed, merged over `preset` ('clean', "
      "'realistic', 'hard'). progress(done, total) is called after each frame. The GIL is "
      "released while it renders. ValueError for a bad config or a map too small for the "
      "footprint, RuntimeError when files cannot be written.");
}

}  // namespace

void BindSimulation(py::module_& m) {
  BindTruth(m);
  BindSimulator(m);
  BindSimulationFunctions(m);
}

}  // namespace glvl::python
