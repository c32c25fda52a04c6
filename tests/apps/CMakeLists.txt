# The command-line tools, driven as a user would: exit codes, messages and output files.
set(cases help info presets run_brighton run_bad_frames run_bad_input run_deterministic
          run_announce index_shards index_dask)
if(TARGET glvl-bench)
  list(APPEND cases bench_scenes)  # the benchmark's scene file, not its figures
endif()
if(GLVL_HAVE_SHARED_DATA)
  list(APPEND cases info_turku)
endif()
foreach(case ${cases})
  add_test(NAME apps/${case}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh ${case} ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
endforeach()
# Without Dask's distributed scheduler (python3-distributed, installed by `make deps`) the driver
# cannot run: skipped, saying so.
set_tests_properties(apps/index_dask PROPERTIES SKIP_RETURN_CODE 77)
