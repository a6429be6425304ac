# demosaic: the classical methods, PFADN (pfadn/: model, model file, network, tiling,
# engine), the per-pixel confidence, the settings type and the one factory.
polar_layer_library(demosaic
  SOURCES
    bicubic.cpp
    bilinear.cpp
    confidence_planes.cpp
    demosaic_factory.cpp
    demosaicer.cpp
    frame_demosaicer.cpp
    half_sample_demosaicer.cpp
    intensity_correlation.cpp
    per_worker_demosaicer.cpp
    superpixel.cpp
    pfadn/engine.cpp
    pfadn/model.cpp
    pfadn/model_file.cpp
    pfadn/network.cpp
    pfadn/pfadn_demosaicer.cpp
    pfadn/prepared_weights.cpp
    pfadn/tile_forward.cpp
    pfadn/tile_finish.cpp
    pfadn/tile_plan.cpp
    pfadn/tile_scratch.cpp
  LIBS polar_proto)
# Where the default model is: the installed copy (cmake --install, top-level
# CMakeLists.txt) if there is one, else the source tree's models/.
set_source_files_properties(demosaic_factory.cpp PROPERTIES COMPILE_DEFINITIONS
  "POLAR_INSTALLED_MODEL_DIR=\"${CMAKE_INSTALL_FULL_DATADIR}/polard/models\";POLAR_DEFAULT_MODEL_DIR=\"${PROJECT_SOURCE_DIR}/models\"")
