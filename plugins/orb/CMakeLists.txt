glvl_add_library(orb SOURCES orb.cc HEADERS orb.h PUBLIC_DEPS glvl_feature)
