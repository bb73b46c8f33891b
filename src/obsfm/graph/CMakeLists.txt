obsfm_add_library(obsfm_graph
  SRCS match_graph.cc
  DEPS obsfm_pairs Eigen3::Eigen)

obsfm_add_test(graph match_graph_test SRCS match_graph_test.cc DEPS obsfm_graph)
