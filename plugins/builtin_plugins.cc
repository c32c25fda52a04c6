#include "plugins/builtin_plugins.h"

#include "libglvl/feature/detector.h"
#include "libglvl/feature/matcher.h"
#include "libglvl/retrieval/global_descriptor.h"
#include "plugins/dnn/dnn.h"
#include "plugins/orb/orb.h"
#include "plugins/sift/sift.h"

namespace glvl {

void RegisterBuiltinPlugins() {
  RegisterSiftPlugin(&DetectorRegistry());
  RegisterOrbPlugin(&DetectorRegistry());
  RegisterDnnPlugin(&DetectorRegistry(), &GlobalDescriptorRegistry(), &MatcherRegistry());
  RegisterBuiltinMatchers(&MatcherRegistry());
  RegisterBuiltinRetrievers(&GlobalDescriptorRegistry());
}

}  // namespace glvl
