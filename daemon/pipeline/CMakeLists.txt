# pipeline: camera frames -> decode -> demosaic on the pool -> publish, snapshots.
polar_layer_library(pipeline SOURCES frame_pipeline.cpp)
