obsfm_add_library(obsfm_cluster
  SRCS links.cc traffic.cc
  DEPS fmt::fmt Threads::Threads)

obsfm_add_test(cluster links_test SRCS links_test.cc DEPS obsfm_cluster)
