# pipeline: camera frames -> decode -> demosaic on the pool -> publish, snapshots; the
# daemon-side recorder on the camera's frame tap.
polar_layer_library(pipeline SOURCES frame_pipeline.cpp frame_recording.cpp)
