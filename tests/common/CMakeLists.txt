surgym_test(common_test SOURCES config_test.cc csv_test.cc rng_test.cc LIBS surgym_common)
