# recording: polard recordings (HDF5 files of raw mosaics and their metadata,
# docs/recording.md): the writer, the reader and the writer thread behind a bounded queue.
polar_layer_library(recording
  SOURCES
    frame_recorder.cpp
    mosaic_chunk.cpp
    recording_layout.cpp
    recording_names.cpp
    recording_reader.cpp
    recording_writer.cpp
  LIBS hdf5::hdf5 ZLIB::ZLIB Threads::Threads)
