// Opens a map through an installed glvl and prints its resolution.
#include <cstdio>

#include "libglvl/georef/geo_map.h"

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const glvl::GeoMap map = glvl::GeoMap::Open(argv[1]);
  std::printf("%.2f m/px\n", map.meters_per_pixel());
  return 0;
}
