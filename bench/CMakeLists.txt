# Benchmarks: programs that print figures and side-by-side ratios (never run as tests).
# A one-file bench is bench/<name>_bench.cpp; a bench in sections is a folder (bench/pfadn/).
file(GLOB POLAR_BENCHES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(b ${POLAR_BENCHES})
  get_filename_component(name ${b} NAME_WE)
  string(REPLACE "_" "-" exe "polar-${name}")
  add_executable(${exe} ${b})
  polar_strict(${exe})
  target_link_libraries(${exe} PRIVATE polar_core polar_scene)
  target_compile_definitions(${exe} PRIVATE POLAR_SHARED_DIR="${POLAR_SHARED_DIR}"
                                            POLAR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()

# The PFADN bench (bench/pfadn/, one file per section) runs the same network through
# OpenCV DNN and PyTorch (bench/pfadn_torch.py) for side-by-side ratios.
file(GLOB POLAR_PFADN_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/pfadn/*.cpp)
add_executable(polar-pfadn-bench ${POLAR_PFADN_BENCH_SOURCES})
polar_strict(polar-pfadn-bench)
target_link_libraries(polar-pfadn-bench PRIVATE polar_core opencv_dnn)
target_compile_definitions(polar-pfadn-bench PRIVATE POLAR_SHARED_DIR="${POLAR_SHARED_DIR}"
                                                     POLAR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                     POLAR_BENCH_OPENCV_DNN=1)
