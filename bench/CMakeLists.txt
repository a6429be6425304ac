# Benchmarks: programs that print figures and side-by-side ratios (never run as tests).
# A one-file bench is bench/<name>_bench.cpp; a bench in sections is a folder (bench/pfadn/).
foreach(b demosaic_bench.cpp)
  get_filename_component(name ${b} NAME_WE)
  string(REPLACE "_" "-" exe "polar-${name}")
  add_executable(${exe} ${b})
  polar_strict(${exe})
  target_link_libraries(${exe} PRIVATE polar_demosaic polar_scene)
  target_compile_definitions(${exe} PRIVATE POLAR_SHARED_DIR="${POLAR_SHARED_DIR}"
                                            POLAR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()

# The AoLP sigma's calibration (demosaic/confidence_planes.h): coverage per method on
# rendered scenes with ground truth, and --fit for the table of confidence_planes.cpp.
add_executable(polar-confidence-bench confidence_bench.cpp)
polar_strict(polar-confidence-bench)
target_link_libraries(polar-confidence-bench PRIVATE polar_demosaic polar_scene)

# The PFADN bench (bench/pfadn/, one file per section) runs the same network through
# OpenCV DNN and PyTorch (bench/pfadn_torch.py) for side-by-side ratios.
add_executable(polar-pfadn-bench
  pfadn/main.cpp
  pfadn/options.cpp
  pfadn/inputs.cpp
  pfadn/timing.cpp
  pfadn/fma_peak.cpp
  pfadn/layer_profile.cpp
  pfadn/opencv_dnn.cpp
  pfadn/torch_baseline.cpp)
polar_strict(polar-pfadn-bench)
target_link_libraries(polar-pfadn-bench PRIVATE polar_demosaic polar_model_import opencv_dnn)
target_compile_definitions(polar-pfadn-bench PRIVATE POLAR_SHARED_DIR="${POLAR_SHARED_DIR}"
                                                     POLAR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                     POLAR_BENCH_OPENCV_DNN=1)

# CURVE's cost on the stream: the real FramePublisher, NULL vs CURVE (with the real ZAP
# authenticator), to a SUB over tcp loopback; frames/s and MB/s side by side.
add_executable(polar-publish-security-bench publish_security_bench.cpp)
polar_strict(polar-publish-security-bench)
target_link_libraries(polar-publish-security-bench PRIVATE polar_publish polar_security cppzmq)

# The live bench (bench/live/): polar-fake-camera replaying pre-rendered full-resolution frames
# -> polard (PFADN) -> the Python subscriber; published fps, end-to-end latency, drops, skips,
# order, and "N cores -> M fps". A script; build/bench/polar-live-bench runs it on this tree.
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/polar-live-bench
     CONTENT "#!/bin/sh\nexec /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/live/live_bench.py --build-dir ${PROJECT_BINARY_DIR} \"$@\"\n"
     FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
add_custom_target(polar-live-bench SOURCES live/live_bench.py)
add_dependencies(polar-live-bench polard polar-fake-camera polar_proto_python)

# Batch reprocessing (polarctl demosaic --input REC.h5 --output OUT.h5, client/batch_runner.h)
# against the engine's in-memory ms/frame, side by side in one run, with the ratio.
add_executable(polar-batch-bench batch/main.cpp)
polar_strict(polar-batch-bench)
target_link_libraries(polar-batch-bench PRIVATE polar_client polar_model_import)
target_compile_definitions(polar-batch-bench PRIVATE POLAR_SHARED_DIR="${POLAR_SHARED_DIR}")

# Recording (bench/record/): the writer's ceiling per compression (polar-record-writer-bench),
# and polard's own recorder on the fake camera at full resolution (polar-record-bench, a script
# that runs both): frames written/lost, MB/s, write ms p50/p99, ratio. bench/record/README.md.
add_executable(polar-record-writer-bench record/writer_bench.cpp)
polar_strict(polar-record-writer-bench)
target_link_libraries(polar-record-writer-bench PRIVATE polar_recording polar_scene)
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/polar-record-bench
     CONTENT "#!/bin/sh\nexec /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/record/record_bench.py --build-dir ${PROJECT_BINARY_DIR} \"$@\"\n"
     FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
add_custom_target(polar-record-bench SOURCES record/record_bench.py)
add_dependencies(polar-record-bench polard polar-fake-camera polarctl polar-record-writer-bench)

# The web view's viewers (bench/web/): fake camera + polard at the demo's settings with [http]
# on, 0 against 20 /stream.mjpg viewers (fps, drops by cause, polard's CPU, side by side with
# the ratio, medians over rounds), then a viewer that stops reading (dropped, polard's RSS).
# A script; build/bench/polar-web-bench runs it on this tree. bench/web/README.md.
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/polar-web-bench
     CONTENT "#!/bin/sh\nexec /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/web/web_bench.py --build-dir ${PROJECT_BINARY_DIR} \"$@\"\n"
     FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
add_custom_target(polar-web-bench SOURCES web/web_bench.py)
add_dependencies(polar-web-bench polard polar-fake-camera polarctl)

# One live-view picture's cost on the web view's encoder thread (bench/web/pictures_bench.cpp):
# the view frame and each view's JPEG, at the demo's size and the sensor's.
add_executable(polar-web-pictures-bench web/pictures_bench.cpp)
polar_strict(polar-web-pictures-bench)
target_link_libraries(polar-web-pictures-bench PRIVATE polar_web)
