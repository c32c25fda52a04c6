// A learned model's sidecar file (plugins/dnn: the .yaml beside each .onnx), read as the feature
// models' (DnnModelSpec) and as the matchers' (LightGlueModelSpec). The graph it names is not
// loaded: that is OpenCV's ONNX importer.
#include "plugins/dnn/dnn_model.h"
#include "plugins/dnn/lightglue.h"
#include "tests/fuzz/fuzz_util.h"

namespace glvl {

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = fuzz::WriteInput("model.yaml", data, size);
  fuzz::ExpectContractErrors([&] { DnnModelSpec::Load(path); });
  fuzz::ExpectContractErrors([&] { LightGlueModelSpec::Load(path); });
  return 0;
}

}  // namespace glvl
