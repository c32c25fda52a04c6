# One folder per plugin, each its own target with a Register<Name>Plugin() function.
add_subdirectory(sift)
add_subdirectory(orb)
