// Opens a map through an installed glvl and prints its resolution; with --dnn, loads the installed
// XFeat model instead and prints its descriptor size.
#include <cstdio>
#include <cstring>
#include <string>

#include "libglvl/georef/geo_map.h"
#include "libglvl/localization/localizer.h"  // the installed headers are complete
#include "plugins/dnn/dnn_model.h"

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  if (std::strcmp(argv[1], "--dnn") == 0) {
    const auto model = glvl::DnnModel::Get(glvl::ResolveDnnModel("xfeat"));
    std::printf("xfeat: %d-d descriptors\n", model->spec().descriptor_dim);
    return 0;
  }
  // The options pattern's templates (libglvl/util/options.h) compile and link from the install.
  const std::string ransac = glvl::LocalizerOptions().ransac.ToConfig().ToYaml();
  if (ransac.find("method: magsac") == std::string::npos) {
    return 3;
  }
  const glvl::GeoMap map = glvl::GeoMap::Open(argv[1]);
  std::printf("%.2f m/px\n", map.meters_per_pixel());
  return 0;
}
