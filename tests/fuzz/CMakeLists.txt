# Fuzz targets of glvl's loaders (README.md here). Each target is built two ways:
#  - with GLVL_BUILD_FUZZERS=ON (clang, `make fuzz`): a libFuzzer binary <target>_fuzzer, run for
#    a bounded time from its committed corpus;
#  - otherwise, in the test build: the same target with replay_main.cc, one CTest test
#    fuzz/<target> that replays the committed corpus (and so under `make sanitize`).
# One line: tests/fuzz/run_fuzzers.sh reads the list from it.
set(GLVL_FUZZ_TARGETS config camera meta_csv truth_csv tiles_csv image_meta index reduced_index dnn_sidecar)
set(GLVL_FUZZ_DEPS_config glvl::localization glvl::tracking glvl::plugins)
set(GLVL_FUZZ_DEPS_camera glvl::camera)
set(GLVL_FUZZ_DEPS_meta_csv glvl::camera)
set(GLVL_FUZZ_DEPS_truth_csv glvl::localization)
set(GLVL_FUZZ_DEPS_tiles_csv glvl::georef opencv_imgcodecs)
set(GLVL_FUZZ_DEPS_image_meta glvl::camera)
set(GLVL_FUZZ_DEPS_index glvl::retrieval glvl::testing glvl::plugins)
set(GLVL_FUZZ_DEPS_reduced_index ${GLVL_FUZZ_DEPS_index})
set(GLVL_FUZZ_DEPS_dnn_sidecar glvl::dnn)

add_library(glvl_fuzz_util STATIC fuzz_util.cc)
target_link_libraries(glvl_fuzz_util PUBLIC glvl::util)
target_include_directories(glvl_fuzz_util PUBLIC ${PROJECT_SOURCE_DIR})

add_custom_target(glvl_fuzzers)
foreach(name ${GLVL_FUZZ_TARGETS})
  set(target ${name}_fuzzer)
  add_executable(${target} ${name}_fuzzer.cc)
  target_link_libraries(${target} PRIVATE glvl_fuzz_util ${GLVL_FUZZ_DEPS_${name}})
  add_dependencies(glvl_fuzzers ${target})
  if(GLVL_BUILD_FUZZERS)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  else()
    target_sources(${target} PRIVATE replay_main.cc)
    add_test(NAME fuzz/${name}
             COMMAND ${target} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  endif()
endforeach()
