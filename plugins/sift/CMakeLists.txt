glvl_add_library(sift SOURCES sift.cc HEADERS sift.h PUBLIC_DEPS glvl_feature)
