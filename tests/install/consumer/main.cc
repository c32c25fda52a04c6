// Opens a map through an installed glvl and prints its resolution; with --dnn, loads the installed
// XFeat model instead and prints its descriptor size.
#include <cstdio>
#include <cstring>

#include "libglvl/georef/geo_map.h"
#include "plugins/dnn/dnn_model.h"

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  if (std::strcmp(argv[1], "--dnn") == 0) {
    const auto model = glvl::DnnModel::Get(glvl::ResolveDnnModel("xfeat"));
    std::printf("xfeat: %d-d descriptors\n", model->spec().descriptor_dim);
    return 0;
  }
  const glvl::GeoMap map = glvl::GeoMap::Open(argv[1]);
  std::printf("%.2f m/px\n", map.meters_per_pixel());
  return 0;
}
