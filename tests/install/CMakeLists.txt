# find_package(glvl) from an installed tree, as a user's project does it.
add_test(NAME install/find_package
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/find_package_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
