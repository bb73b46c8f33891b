# The paper's evaluation over rendered blocks: the one module beside exe/
# that links both the pipeline and the renderer.
obsfm_add_library(obsfm_eval
  SRCS eval_pipeline.cc
  DEPS obsfm_pipeline obsfm_synthetic)
