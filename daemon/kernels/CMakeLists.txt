# kernels: the compute kernels of every CPU tier and the dispatch object (kernel_set.h).
# Each SIMD tier is compiled from its own sources with its own flags (never -march=native);
# select_kernel_set() picks one at run time.
set(POLAR_AVX2_SOURCES avx2/demosaic_rows.cpp avx2/pfadn_layers.cpp avx2/polar_math.cpp)
set(POLAR_AVX512_SOURCES avx512/demosaic_rows.cpp avx512/pfadn_layers.cpp avx512/polar_math.cpp)
# The bf16 PFADN layers (kernels/pfadn_layers_bf16.h): the avx512 flags plus AVX512_BF16.
set(POLAR_AVX512_BF16_SOURCES avx512_bf16/pfadn_layers.cpp)
polar_layer_library(kernels
  SOURCES
    cpu_tier.cpp
    kernel_set.cpp
    precision.cpp
    pfadn_layers_bf16.cpp
    reference/pfadn_layers_bf16.cpp
    polar_math.cpp
    reference/pfadn_layers.cpp
    reference/polar_math.cpp
    generic/demosaic_rows.cpp
    generic/pfadn_layers.cpp
    generic/polar_math.cpp
    ${POLAR_AVX2_SOURCES}
    ${POLAR_AVX512_SOURCES}
    ${POLAR_AVX512_BF16_SOURCES})
set_source_files_properties(${POLAR_AVX2_SOURCES} PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma;-mf16c")
set_source_files_properties(${POLAR_AVX512_SOURCES} PROPERTIES
  COMPILE_OPTIONS "-mavx512f;-mavx512bw;-mavx512dq;-mavx512vl;-mavx2;-mfma;-mf16c")
set_source_files_properties(${POLAR_AVX512_BF16_SOURCES} PROPERTIES
  COMPILE_OPTIONS "-mavx512bf16;-mavx512f;-mavx512bw;-mavx512dq;-mavx512vl;-mavx2;-mfma;-mf16c")
