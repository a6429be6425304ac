# Benchmarks: programs that print figures and side-by-side ratios (never run as tests).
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
# The PFADN bench runs the same network through OpenCV DNN for a side-by-side ratio.
target_link_libraries(polar-pfadn-bench PRIVATE opencv_dnn)
target_compile_definitions(polar-pfadn-bench PRIVATE POLAR_BENCH_OPENCV_DNN=1)
