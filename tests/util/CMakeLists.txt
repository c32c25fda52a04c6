glvl_add_test(util SOURCES config_test.cc csv_test.cc registry_test.cc DEPS glvl::util)
