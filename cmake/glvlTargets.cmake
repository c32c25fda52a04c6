# glvl_add_library(NAME [NOT_IN_UMBRELLA] SOURCES ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...])
# One static library per layer or plugin, exported as glvl::NAME and added to the umbrella
# glvl::glvl; NOT_IN_UMBRELLA (the test helpers) is exported and installed, for a plugin's own
# tests, but not linked into every user's program.
# Headers are included as "libglvl/<layer>/<file>.h" or "plugins/<name>/<file>.h" from the source root,
# and installed under the same paths.
set(GLVL_LIBRARIES "" CACHE INTERNAL "")
function(glvl_add_library name)
  cmake_parse_arguments(ARG "NOT_IN_UMBRELLA" "" "SOURCES;HEADERS;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(glvl_${name} STATIC ${ARG_SOURCES})
  add_library(glvl::${name} ALIAS glvl_${name})
  set_target_properties(glvl_${name} PROPERTIES EXPORT_NAME ${name} OUTPUT_NAME glvl_${name})
  target_include_directories(glvl_${name} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                                 $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/glvl>)
  target_link_libraries(glvl_${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  file(RELATIVE_PATH rel "${PROJECT_SOURCE_DIR}" "${CMAKE_CURRENT_SOURCE_DIR}")
  install(FILES ${ARG_HEADERS} DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/glvl/${rel}")
  install(TARGETS glvl_${name} EXPORT glvlTargets ARCHIVE DESTINATION "${CMAKE_INSTALL_LIBDIR}")
  if(NOT ARG_NOT_IN_UMBRELLA)
    set(GLVL_LIBRARIES ${GLVL_LIBRARIES} glvl_${name} CACHE INTERNAL "")
  endif()
endfunction()
