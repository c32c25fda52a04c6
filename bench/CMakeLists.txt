# The benchmark suite (GitHub issue 4): accuracy, retrieval recall, scaling and speed tables.
# Never part of the tests (no add_test here): built as glvl-bench and run with `make bench`.
find_package(CLI11 2 REQUIRED CONFIG)
# libmatio reads the Akagi pairs' control points (MATLAB .mat files) for the matcher table.
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)

# nlohmann/json (Debian's nlohmann-json3-dev, header only) writes the results' JSON.
find_package(nlohmann_json 3 REQUIRED)

add_executable(glvl-bench calibration.cc glvl_bench.cc integrity_report.cc matcher_table.cc
                          methods.cc naive_baseline.cc plots.cc report.cc report_json.cc report_util.cc
                          retrieval_dump.cc rows.cc scene_file.cc scene_maps.cc scenes.cc targets.cc
                          tracking_report.cc)
target_link_libraries(glvl-bench PRIVATE glvl glvl_plugins glvl_app_common CLI11::CLI11 PkgConfig::MATIO
                                         nlohmann_json::nlohmann_json)
# Headers are included as "bench/..." from the repository root; the data paths default to it.
get_filename_component(GLVL_BENCH_SOURCE_DIR "${CMAKE_CURRENT_SOURCE_DIR}/.." ABSOLUTE)
target_include_directories(glvl-bench PRIVATE "${GLVL_BENCH_SOURCE_DIR}")
target_compile_definitions(glvl-bench PRIVATE GLVL_BENCH_SOURCE_DIR="${GLVL_BENCH_SOURCE_DIR}")
