# views: pictures and files a person looks at — the colours of the polarization views
# (PNG previews, JPEG for the web view), a snapshot's files, their zip, protobuf as JSON.
polar_layer_library(views
  SOURCES
    json_text.cpp
    preview_images.cpp
    snapshot_files.cpp
    view_colours.cpp
    view_pictures.cpp
    zip_archive.cpp
  LIBS polar_proto opencv_core opencv_imgcodecs opencv_imgproc PkgConfig::LIBARCHIVE)
