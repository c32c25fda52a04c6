// RegisterBuiltinPlugins(): registers every plugin that ships with glvl, as GDALAllRegister()
// does for GDAL's drivers. Call it once before creating a Localizer from a config; it is
// idempotent. A custom plugin registers itself the same way, into the same registries.
#pragma once

namespace glvl {

// Detectors "sift", "orb" and "dnn"; matchers "bruteforce", "flann" and "lightglue"; retrievers
// "exhaustive", "vlad" and "dnn" (plugins/dnn: learned models through OpenCV DNN).
void RegisterBuiltinPlugins();

}  // namespace glvl
