add_executable(glvl-simulate main.cc)
target_link_libraries(glvl-simulate PRIVATE glvl_app_common)
install(TARGETS glvl-simulate RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
