glvl_add_test(util SOURCES binary_io_test.cc config_test.cc csv_test.cc options_test.cc
  progress_test.cc registry_test.cc strings_test.cc DEPS glvl::util)
