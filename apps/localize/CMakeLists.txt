add_executable(glvl-localize main.cc index_command.cc info_command.cc presets_command.cc
  run_command.cc)
target_link_libraries(glvl-localize PRIVATE glvl_app_common)
install(TARGETS glvl-localize RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
