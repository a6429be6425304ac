// 8-float AVX2+FMA vector operations for kernels/pfadn_layers_simd.inc, shared by the
// avx2 tier and the avx512 tier (for 8-channel layers); each tier adds its register-
// block sizes. Included inside a tier's anonymous namespace, after <immintrin.h>.
struct YmmOps {
  static constexpr int W = 8;
  using V = __m256;
  using Mask = __m256i;

  static Mask mask_first(int n) {
    return _mm256_cmpgt_epi32(_mm256_set1_epi32(n), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
  }
  static V zero() { return _mm256_setzero_ps(); }
  static V set1(float v) { return _mm256_set1_ps(v); }
  static V load(const float *p) { return _mm256_loadu_ps(p); }
  static V load(const float *p, Mask m) { return _mm256_maskload_ps(p, m); }
  static void store(float *p, V v) { _mm256_storeu_ps(p, v); }
  static void store(float *p, V v, Mask m) { _mm256_maskstore_ps(p, m, v); }
  static V fma(V a, V b, V c) { return _mm256_fmadd_ps(a, b, c); }
  static V add(V a, V b) { return _mm256_add_ps(a, b); }
  static V sub(V a, V b) { return _mm256_sub_ps(a, b); }
  static V max0(V a) { return _mm256_max_ps(a, _mm256_setzero_ps()); }
  static float hsum(V a) {
    __m128 s = _mm_add_ps(_mm256_castps256_ps128(a), _mm256_extractf128_ps(a, 1));
    s = _mm_add_ps(s, _mm_movehl_ps(s, s));
    s = _mm_add_ss(s, _mm_movehdup_ps(s));
    return _mm_cvtss_f32(s);
  }
};
