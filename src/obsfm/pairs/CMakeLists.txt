obsfm_add_library(obsfm_pairs
  SRCS src_intertest.cc spatial_pairs.cc
  DEPS obsfm_geometry obsfm_util nanoflann::nanoflann)

obsfm_add_test(pairs src_intertest_test SRCS src_intertest_test.cc
  DEPS obsfm_pairs obsfm_priors)
obsfm_add_test(pairs spatial_pairs_test SRCS spatial_pairs_test.cc
  DEPS obsfm_pairs)
