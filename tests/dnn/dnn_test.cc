#include "plugins/dnn/dnn.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>

#include "libglvl/testing/detector_conformance.h"
#include "libglvl/util/strings.h"
#include "plugins/builtin_plugins.h"
#include "plugins/dnn/dnn_model.h"
#include "plugins/dnn/dnn_postprocess.h"
#include "tests/test_util.h"

namespace glvl {
namespace {

namespace fs = std::filesystem;

// Every model of the graph contract. A model is tested once its .onnx is committed; from then on
// its reference file (tests/dnn/data/<name>_reference.yml.gz, written from PyTorch) must exist.
const std::vector<std::string> kModels = {"xfeat", "glvl_joint", "glvl_separate"};

std::string ModelsDir() { return test::SourcePath("plugins/dnn/models"); }
std::string Sidecar(const std::string& model) { return ModelsDir() + "/" + model + ".yaml"; }
bool HasOnnx(const std::string& model) {
  return fs::is_regular_file(ModelsDir() + "/" + model + ".onnx");
}

cv::Mat TestImage() {
  const cv::Mat image =
      cv::imread(test::SourcePath("tests/dnn/data/brighton_256x320.png"), cv::IMREAD_GRAYSCALE);
  REQUIRE(image.size() == cv::Size(320, 256));
  return image;
}

std::unique_ptr<Detector> CreateDetector(const std::string& yaml) {
  RegisterDnnPlugin(&DetectorRegistry(), &GlobalDescriptorRegistry());
  Config block = Config::Parse("name: dnn\n" + yaml, "run.yaml");
  return DetectorRegistry().Create(block);
}

std::unique_ptr<GlobalDescriptor> CreateRetriever(const std::string& yaml) {
  RegisterDnnPlugin(&DetectorRegistry(), &GlobalDescriptorRegistry());
  Config block = Config::Parse("name: dnn\n" + yaml, "run.yaml");
  return GlobalDescriptorRegistry().Create(block);
}

// A C x rows x cols output as the reference file stores it: C x (rows * cols).
cv::Mat AsRows(const cv::Mat& map) {
  return cv::Mat(map.size[0], map.size[1] * map.size[2], CV_32F,
                 const_cast<float*>(map.ptr<float>()));
}

// The text of the bundled xfeat sidecar with its onnx path made absolute, so that edited copies
// can live in a temporary folder.
std::string XfeatSidecarText() {
  std::ifstream file(Sidecar("xfeat"));
  std::stringstream text;
  text << file.rdbuf();
  std::string yaml = text.str();
  const std::string key = "onnx: xfeat.onnx";
  REQUIRE(yaml.find(key) != std::string::npos);
  yaml.replace(yaml.find(key), key.size(), "onnx: " + ModelsDir() + "/xfeat.onnx");
  return yaml;
}

// `text` with the line starting with `key` replaced by `line` ("" removes it).
std::string ReplaceLine(const std::string& text, const std::string& key, const std::string& line) {
  std::istringstream in(text);
  std::string out, current;
  while (std::getline(in, current)) {
    if (current.rfind(key + ":", 0) == 0) {
      if (!line.empty()) out += line + "\n";
    } else {
      out += current + "\n";
    }
  }
  return out;
}

TEST_CASE("Dnn: C++ outputs equal the PyTorch reference for every committed model", "[dnn]") {
  const std::string model = GENERATE(from_range(kModels));
  CAPTURE(model);
  if (!HasOnnx(model)) {
    WARN(model << ".onnx is not committed yet: not tested");
    return;
  }
  const std::string reference_path =
      test::SourcePath("tests/dnn/data/" + model + "_reference.yml.gz");
  INFO("a committed model needs its reference file " << reference_path);
  REQUIRE(fs::is_regular_file(reference_path));
  cv::FileStorage reference(reference_path, cv::FileStorage::READ);
  REQUIRE(reference.isOpened());
  const double tolerance = static_cast<double>(reference["tolerance"]);
  REQUIRE(tolerance > 0);
  const int max_features =
      reference["max_features"].empty() ? 500 : static_cast<int>(reference["max_features"]);

  const std::shared_ptr<const DnnModel> runner = DnnModel::Get(Sidecar(model));
  const DnnModelSpec& spec = runner->spec();
  const cv::Mat image = TestImage();
  const DnnOutputs outputs = runner->Run(image);

  // Raw outputs: every element within the reference's tolerance.
  const std::pair<std::string, cv::Mat> raw[] = {{"semi", outputs.semi},
                                                 {"desc", outputs.desc},
                                                 {"heatmap", outputs.heatmap},
                                                 {"global", outputs.global}};
  for (const auto& [key, map] : raw) {
    CAPTURE(key);
    cv::Mat expected;
    reference[key] >> expected;
    REQUIRE(expected.empty() == map.empty());
    if (map.empty()) continue;
    const cv::Mat got = AsRows(map);
    REQUIRE(got.size() == expected.size());
    CHECK(cv::norm(got, expected, cv::NORM_INF) <= tolerance);
  }

  // Keypoints: with the reference's max_features, at least 95% of the reference keypoints have a
  // C++ keypoint within 0.5 px, and the two descriptors of at least 95% of those pairs have a dot
  // product above 0.99. (Not all: scores near the cut-off of the top 500 may swap, and the
  // sampling conventions differ slightly, see below.)
  cv::Mat keypoints, descriptors;
  reference["keypoints"] >> keypoints;
  reference["descriptors"] >> descriptors;
  REQUIRE(keypoints.cols == 3);
  REQUIRE(descriptors.rows == keypoints.rows);
  REQUIRE(descriptors.cols == spec.descriptor_dim);
  const std::unique_ptr<Detector> detector =
      CreateDetector("model: " + model + "\nmax_features: " + std::to_string(max_features) + "\n");
  const Features features = detector->Detect(image);
  CHECK(features.size() == static_cast<std::size_t>(keypoints.rows));
  int near = 0, similar = 0;
  double dot_sum = 0;
  for (int r = 0; r < keypoints.rows; ++r) {
    const cv::Point2f point(keypoints.at<float>(r, 0), keypoints.at<float>(r, 1));
    int best = -1;
    double best_distance = 0.5;
    for (std::size_t i = 0; i < features.size(); ++i) {
      const double distance = cv::norm(features.keypoints[i].pt - point);
      if (distance <= best_distance) best_distance = distance, best = static_cast<int>(i);
    }
    if (best < 0) continue;
    ++near;
    const double dot = features.descriptors.row(best).dot(descriptors.row(r));
    dot_sum += dot;
    if (dot > 0.99) ++similar;
  }
  CAPTURE(near, similar, dot_sum / std::max(near, 1));
  CHECK(near >= 0.95 * keypoints.rows);
  CHECK(similar >= 0.95 * near);
  // On average the descriptors agree to 5e-4: XFeat's reference samples the map at x / (W - 1)
  // of its width, up to 1/16 cell from the pixel-centre convention the C++ side uses (measured:
  // mean dot product 0.99976 for xfeat).
  CHECK(dot_sum / std::max(near, 1) > 0.9995);

  // The global descriptor, for models that have one.
  cv::Mat global;
  reference["global_descriptor"] >> global;
  if (!global.empty()) {
    const cv::Mat described = CreateRetriever("model: " + model + "\n")->Describe(image, {});
    REQUIRE(described.size() == global.size());
    CHECK(described.dot(global) > 0.999);
  }
}

TEST_CASE("Dnn: the detector passes the conformance checks", "[dnn]") {
  const auto [model, yaml] = GENERATE(table<std::string, std::string>({
      {"xfeat", ""},
      {"xfeat", "max_features: 30\nnms_radius: 0\n"},
      {"xfeat", "detection_threshold: 0.2\nnms_radius: 4\n"},
      {"glvl_joint", ""},
      {"glvl_separate", ""},
  }));
  CAPTURE(model, yaml);
  if (!HasOnnx(model)) return;
  const std::unique_ptr<Detector> detector = CreateDetector("model: " + model + "\n" + yaml);
  CHECK(detector->Name() == "dnn");
  CHECK(detector->Norm() == DescriptorNorm::kL2);
  const std::vector<std::string> failures = CheckDetectorConformance(*detector);
  INFO(Join(failures, "\n"));
  CHECK(failures.empty());
}

TEST_CASE("Dnn: options tune the detection", "[dnn]") {
  const cv::Mat image = TestImage();
  const Features base = CreateDetector("model: xfeat\n")->Detect(image);
  const Features strict = CreateDetector("model: xfeat\ndetection_threshold: 0.3\n")->Detect(image);
  const Features wide = CreateDetector("model: xfeat\nnms_radius: 6\n")->Detect(image);
  const Features few = CreateDetector("model: xfeat\nmax_features: 40\n")->Detect(image);
  REQUIRE(base.size() > 100);
  CHECK(strict.size() < base.size());
  CHECK(wide.size() < base.size());
  REQUIRE(few.size() == 40);
  for (int i = 0; i < 40; ++i) CHECK(few.keypoints[i].pt == base.keypoints[i].pt);
  for (int row = 0; row < base.descriptors.rows; ++row) {
    CHECK(cv::norm(base.descriptors.row(row)) == Approx(1).epsilon(1e-5));
  }
  // NMS: no two keypoints closer than the radius in both axes.
  for (std::size_t i = 0; i < wide.size(); ++i) {
    for (std::size_t j = i + 1; j < wide.size(); ++j) {
      const cv::Point2f d = wide.keypoints[i].pt - wide.keypoints[j].pt;
      CHECK((std::abs(d.x) > 6 || std::abs(d.y) > 6));
    }
  }
}

TEST_CASE("Dnn: a detector and a retriever of one model share one forward pass", "[dnn]") {
  const std::unique_ptr<Detector> detector = CreateDetector("model: xfeat\n");
  const std::unique_ptr<GlobalDescriptor> retriever = CreateRetriever("model: xfeat\n");
  const std::shared_ptr<const DnnModel> model = DnnModel::Get(ResolveDnnModel("xfeat"));
  const cv::Mat image = TestImage();
  const long long before = model->ForwardPasses();
  const Features features = detector->Detect(image);
  const cv::Mat descriptor = retriever->Describe(image, features);
  CHECK(model->ForwardPasses() == before + 1);
  // A view of the same pixels hits the cache too; other pixels do not.
  cv::Mat larger(300, 400, CV_8UC1, cv::Scalar(0));
  image.copyTo(larger(cv::Rect(10, 20, 320, 256)));
  CHECK(cv::norm(retriever->Describe(larger(cv::Rect(10, 20, 320, 256)), {}), descriptor,
                 cv::NORM_INF) == 0);
  CHECK(model->ForwardPasses() == before + 1);
  cv::Mat changed = image.clone();
  changed.at<uchar>(100, 100) ^= 1;
  detector->Detect(changed);
  CHECK(model->ForwardPasses() == before + 2);
}

TEST_CASE("Dnn: detectors of one model give the same features from several threads", "[dnn]") {
  const std::vector<std::string> failures = CheckConcurrentDetection(
      *CreateDetector("model: xfeat\nmax_features: 300\n"), cv::Size(160, 128));
  for (const std::string& failure : failures) UNSCOPED_INFO(failure);
  CHECK(failures.empty());
}

TEST_CASE("Dnn: the retriever gives an L2-normalised GeM descriptor", "[dnn]") {
  const cv::Mat image = TestImage();
  const std::unique_ptr<GlobalDescriptor> retriever = CreateRetriever("model: xfeat\n");
  CHECK(retriever->Name() == "dnn");
  CHECK_FALSE(retriever->NeedsTraining());
  const cv::Mat descriptor = retriever->Describe(image, {});
  REQUIRE(descriptor.rows == 1);
  CHECK(descriptor.type() == CV_32F);
  CHECK(descriptor.cols == 64);  // xfeat has no global output: GeM over desc
  CHECK(cv::norm(descriptor) == Approx(1).epsilon(1e-5));
  // The same as GeM of the model's map, with the sidecar's p unless overridden.
  const DnnOutputs outputs = DnnModel::Get(ResolveDnnModel("xfeat"))->Run(image);
  CHECK(cv::norm(descriptor, GemDescriptor(outputs.desc, 3.0), cv::NORM_INF) < 1e-6);
  const cv::Mat p1 = CreateRetriever("model: xfeat\ngem_p: 1\n")->Describe(image, {});
  CHECK(cv::norm(p1, GemDescriptor(outputs.desc, 1.0), cv::NORM_INF) < 1e-6);
  CHECK(cv::norm(p1, descriptor, cv::NORM_INF) > 1e-3);
  // A shifted crop of the same scene is closer than a flipped and inverted one.
  const cv::Mat shifted = image(cv::Rect(16, 8, 288, 240)).clone();
  cv::Mat other;
  cv::flip(255 - image, other, -1);
  const cv::Mat a = retriever->Describe(shifted, {});
  const cv::Mat b = retriever->Describe(other, {});
  CHECK(a.dot(descriptor) > b.dot(descriptor));
}

TEST_CASE("Dnn: registered by RegisterBuiltinPlugins with options written back", "[dnn]") {
  RegisterBuiltinPlugins();
  CHECK(DetectorRegistry().Has("dnn"));
  CHECK(GlobalDescriptorRegistry().Has("dnn"));
  CHECK(DetectorRegistry().Description("dnn").find("XFeat") != std::string::npos);
  Config block = Config::Parse("name: dnn\n", "run.yaml");
  const DnnDetectorOptions options = DnnDetectorOptions::FromConfig(block);
  CHECK(options.model == "xfeat");
  CHECK(block.Require<int>("max_features") == 2000);
  CHECK(block.Require<double>("detection_threshold") == -1);
  CHECK(block.Require<int>("nms_radius") == -1);
  Config retriever = Config::Parse("name: dnn\nmodel: glvl_joint\n", "run.yaml");
  CHECK(DnnRetrieverOptions::FromConfig(retriever).model == "glvl_joint");  // not loaded here
  CHECK(retriever.Require<double>("gem_p") == 0);
}

TEST_CASE("Dnn: models are found in the bundled folder or through GLVL_MODEL_DIR", "[dnn]") {
  CHECK(BundledDnnModels() == std::vector<std::string>{"glvl_joint", "glvl_separate", "xfeat"});
  CHECK(fs::equivalent(ResolveDnnModel("xfeat"), Sidecar("xfeat")));
  CHECK(ResolveDnnModel(Sidecar("xfeat")) == Sidecar("xfeat"));  // a path is taken as is
  test::TempDir dir;
  test::WriteText(dir.File("mine.yaml"), ReplaceLine(XfeatSidecarText(), "model", "model: mine"));
  ::setenv("GLVL_MODEL_DIR", dir.path().c_str(), 1);
  CHECK(DnnModelDir() == dir.path().string());
  CHECK(ResolveDnnModel("mine") == dir.File("mine.yaml"));
  GLVL_CHECK_THROWS(ResolveDnnModel("xfeat", "run.yaml: detector.model"), std::invalid_argument,
                    "run.yaml: detector.model = 'xfeat': no model file " + dir.File("xfeat.yaml") +
                        " (models in " + dir.path().string() + ": mine)");
  ::unsetenv("GLVL_MODEL_DIR");
  CHECK(fs::equivalent(DnnModelDir(), ModelsDir()));
}

TEST_CASE("Dnn: bad models and options are errors naming the file and key", "[dnn]") {
  test::TempDir dir;
  const std::string base = XfeatSidecarText();
  auto sidecar = [&](const std::string& name, const std::string& text) {
    test::WriteText(dir.File(name), text);
    return dir.File(name);
  };
  SECTION("an unknown model name lists the models") {
    GLVL_CHECK_THROWS(CreateDetector("model: superpoint\n"), std::invalid_argument,
                      "run.yaml: model = 'superpoint': no model file " + ModelsDir() +
                          "/superpoint.yaml (models in " + ModelsDir());
  }
  SECTION("a bundled model that is not trained yet says how to make it") {
    // A models folder without the GLVL models, as before `make train`.
    const std::string empty = dir.File("no_models");
    fs::create_directories(empty);
    const char* saved = std::getenv("GLVL_MODEL_DIR");
    const std::string previous = saved ? saved : "";
    setenv("GLVL_MODEL_DIR", empty.c_str(), 1);
    const auto create = [] { return CreateRetriever("model: glvl_separate\n"); };
    GLVL_CHECK_THROWS(create(), std::invalid_argument, "glvl_separate.yaml (models in " + empty);
    GLVL_CHECK_THROWS(create(), std::invalid_argument, "the GLVL models are made by `make train`");
    if (saved) {
      setenv("GLVL_MODEL_DIR", previous.c_str(), 1);
    } else {
      unsetenv("GLVL_MODEL_DIR");
    }
  }
  SECTION("a missing sidecar path") {
    GLVL_CHECK_THROWS(CreateDetector("model: " + dir.File("none.yaml") + "\n"),
                      std::invalid_argument,
                      "run.yaml: model = '" + dir.File("none.yaml") + "': no such sidecar file");
  }
  SECTION("a missing ONNX file") {
    const std::string path = sidecar("lost.yaml", ReplaceLine(base, "onnx", "onnx: lost.onnx"));
    GLVL_CHECK_THROWS(CreateDetector("model: " + path + "\n"), std::runtime_error,
                      path + ": onnx = " + dir.File("lost.onnx") + ": no such file");
  }
  SECTION("a file that is not ONNX") {
    test::WriteText(dir.File("junk.onnx"), "not a graph");
    const std::string path = sidecar("junk.yaml", ReplaceLine(base, "onnx", "onnx: junk.onnx"));
    GLVL_CHECK_THROWS(CreateDetector("model: " + path + "\n"), std::runtime_error,
                      dir.File("junk.onnx") + ": OpenCV DNN cannot load the graph");
  }
  SECTION("an unknown sidecar key") {
    const std::string path = sidecar("typo.yaml", base + "nms_radious: 3\n");
    GLVL_CHECK_THROWS(CreateDetector("model: " + path + "\n"), std::invalid_argument,
                      path + ": unknown key 'nms_radious'; known keys: cell, desc, descriptor_dim");
  }
  SECTION("a missing required sidecar key") {
    const std::string path = sidecar("nodim.yaml", ReplaceLine(base, "descriptor_dim", ""));
    GLVL_CHECK_THROWS(CreateDetector("model: " + path + "\n"), std::invalid_argument,
                      path + ": missing required key 'descriptor_dim'");
  }
  SECTION("an output name that is not in the graph") {
    const std::string path = sidecar("name.yaml", ReplaceLine(base, "semi", "semi: logits"));
    GLVL_CHECK_THROWS(CreateDetector("model: " + path + "\n"), std::invalid_argument,
                      path + ": semi = 'logits' is not an output of " + ModelsDir() +
                          "/xfeat.onnx; its outputs: ");
  }
  SECTION("a wrong channel count") {
    const std::string path =
        sidecar("dim.yaml", ReplaceLine(base, "descriptor_dim", "descriptor_dim: 128"));
    GLVL_CHECK_THROWS(CreateDetector("model: " + path + "\n"), std::invalid_argument,
                      path + ": desc = 'desc' has 64 channels, but descriptor_dim = 128");
  }
  SECTION("a sidecar value out of range or of the wrong kind") {
    const std::string cell = sidecar("cell.yaml", ReplaceLine(base, "cell", "cell: 0"));
    GLVL_CHECK_THROWS(CreateDetector("model: " + cell + "\n"), std::invalid_argument,
                      cell + ": cell = 0, must be >= 1");
    const std::string sampling = sidecar(
        "sampling.yaml", ReplaceLine(base, "descriptor_sampling", "descriptor_sampling: nearest"));
    GLVL_CHECK_THROWS(CreateDetector("model: " + sampling + "\n"), std::invalid_argument,
                      sampling + ": descriptor_sampling = 'nearest', expected bilinear or bicubic");
  }
  SECTION("wrong options") {
    GLVL_CHECK_THROWS(CreateDetector("max_features: 0\n"), std::invalid_argument,
                      "run.yaml: DnnDetectorOptions.max_features = 0, must be > 0");
    GLVL_CHECK_THROWS(CreateDetector("detection_threshold: 1.5\n"), std::invalid_argument,
                      "DnnDetectorOptions.detection_threshold = 1.5, must be < 1");
    GLVL_CHECK_THROWS(CreateDetector("max_feature: 10\n"), std::invalid_argument,
                      "run.yaml: unknown key 'max_feature'; known keys: detection_threshold, "
                      "max_features, model, name, nms_radius");
    GLVL_CHECK_THROWS(CreateRetriever("gem_p: -1\n"), std::invalid_argument,
                      "run.yaml: DnnRetrieverOptions.gem_p = -1, must be > 0 (0: the model's)");
    GLVL_CHECK_THROWS(CreateRetriever("words: 64\n"), std::invalid_argument,
                      "run.yaml: unknown key 'words'; known keys: gem_p, model, name");
  }
}

}  // namespace
}  // namespace glvl
