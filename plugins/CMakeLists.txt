# One folder per plugin, each its own target with a Register<Name>Plugin() function.
add_subdirectory(sift)
add_subdirectory(orb)
add_subdirectory(dnn)

# RegisterBuiltinPlugins(): all of the above, plus the built-in matchers and retrievers.
glvl_add_library(plugins
  SOURCES builtin_plugins.cc
  HEADERS builtin_plugins.h
  PUBLIC_DEPS glvl_sift glvl_orb glvl_dnn glvl_feature glvl_retrieval)
