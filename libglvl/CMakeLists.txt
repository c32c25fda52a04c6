# Layers, lowest first: a layer may use the ones above it in this list, never the ones below.
add_subdirectory(util)
add_subdirectory(georef)
add_subdirectory(camera)
add_subdirectory(feature)
add_subdirectory(retrieval)
add_subdirectory(estimators)
add_subdirectory(simulation)
add_subdirectory(testing)
