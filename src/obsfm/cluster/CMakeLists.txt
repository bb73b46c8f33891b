# The links of a distributed run, its messages, and the coordinator's and
# the workers' parts in a distributed extract and match.
obsfm_add_library(obsfm_cluster
  SRCS links.cc traffic.cc protocol.cc coordinator.cc worker.cc
  DEPS obsfm_feature obsfm_matching obsfm_graph fmt::fmt Threads::Threads)

obsfm_add_test(cluster links_test SRCS links_test.cc DEPS obsfm_cluster)
