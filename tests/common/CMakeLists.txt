canopy_add_test(common_test SOURCES random_test.cc angles_test.cc huge_pages_test.cc DEPS canopy::common)
