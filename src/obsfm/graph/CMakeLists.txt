obsfm_add_library(obsfm_graph
  SRCS match_graph.cc partition.cc
  DEPS obsfm_pairs Eigen3::Eigen Boost::headers)

obsfm_add_test(graph match_graph_test SRCS match_graph_test.cc DEPS obsfm_graph)
obsfm_add_test(graph partition_test SRCS partition_test.cc DEPS obsfm_graph)
