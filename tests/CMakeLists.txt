find_package(Catch2 2 REQUIRED)
include(Catch)

add_library(glvl_test_main OBJECT catch_main.cc)
target_link_libraries(glvl_test_main PUBLIC Catch2::Catch2)

# Real data from ../shared/data (CI has it; a plain clone may not). Tests that read it are built
# only when it is there; the project's own fixtures under data/ are always used.
get_filename_component(GLVL_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)
if(EXISTS "${GLVL_SHARED_DATA}/README.md")
  set(GLVL_HAVE_SHARED_DATA ON)
else()
  set(GLVL_HAVE_SHARED_DATA OFF)
  message(STATUS "glvl: ${GLVL_SHARED_DATA} not found; tests on the shared real data are skipped")
endif()

# glvl_add_test(LAYER SOURCES ... DEPS ...): one executable per layer; each Catch2 TEST_CASE
# becomes a CTest test named LAYER/<test case name>.
function(glvl_add_test layer)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  string(REPLACE "/" "_" target "${layer}_tests")
  add_executable(${target} ${ARG_SOURCES} $<TARGET_OBJECTS:glvl_test_main>)
  target_link_libraries(${target} PRIVATE Catch2::Catch2 ${ARG_DEPS})
  target_compile_definitions(${target} PRIVATE
    GLVL_SOURCE_DIR="${PROJECT_SOURCE_DIR}" GLVL_SHARED_DATA="${GLVL_SHARED_DATA}"
    GLVL_HAVE_SHARED_DATA=$<BOOL:${GLVL_HAVE_SHARED_DATA}>)
  catch_discover_tests(${target} TEST_PREFIX "${layer}/")
endfunction()

add_subdirectory(util)
add_subdirectory(georef)
add_subdirectory(camera)
add_subdirectory(feature)
add_subdirectory(retrieval)
add_subdirectory(estimators)
add_subdirectory(plugins)
add_subdirectory(dnn)
add_subdirectory(simulation)
add_subdirectory(localization)
add_subdirectory(tracking)
add_subdirectory(install)
add_subdirectory(apps)
add_subdirectory(fuzz)  # the fuzz targets' corpora replayed (fuzz/<target>)
