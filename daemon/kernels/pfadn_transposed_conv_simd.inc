// The 5x5 stride-2 transposed convolution of kernels/pfadn_layers.h for
// kernels/pfadn_layers_simd.inc: included by it inside the tier's anonymous namespace.

// The common case, cin = NV whole vectors, two output columns at a time: columns 2i and
// 2i + 1 read the same input cells i, i + 1 (and 2i + 1 also i + 2), so each input vector
// is loaded once for both; several accumulators per column keep the FMA chains short.
template <int NV>
void transposed_pairs(const TransposedConvArgs &a) {
  using V = typename SW::V;
  constexpr int A = NV < 4 ? NV : 4;
  const int cin = a.in.channels;
  for (int y = 0; y < a.out.height; ++y) {
    const int ty0 = y / 2, ty1 = (y + 3) / 2;
    float *out = a.out.at(0, y);
    for (int i = 0; 2 * i < a.out.width; ++i) {
      V even[A], odd[A];
#pragma GCC unroll 4
      for (int j = 0; j < A; ++j)
        even[j] = odd[j] = SW::zero();
      for (int ty = ty0; ty <= ty1; ++ty) {
        const int ky = y + 3 - 2 * ty;
        const float *in0 = a.in.at(i, ty), *in1 = a.in.at(i + 1, ty), *in2 = a.in.at(i + 2, ty);
        const float *k = a.kernel + std::ptrdiff_t(ky * 5) * cin; // + kx * cin
#pragma GCC unroll 16
        for (int cv = 0; cv < NV; ++cv) {
          const int o = cv * SW::W;
          const V v0 = SW::load(in0 + o), v1 = SW::load(in1 + o), v2 = SW::load(in2 + o);
          // Column 2i: cells i, i+1 with kx = 3, 1; column 2i+1: cells i, i+1, i+2 with kx = 4, 2, 0.
          even[cv % A] = SW::fma(v0, SW::load(k + 3 * cin + o), even[cv % A]);
          even[cv % A] = SW::fma(v1, SW::load(k + 1 * cin + o), even[cv % A]);
          odd[cv % A] = SW::fma(v0, SW::load(k + 4 * cin + o), odd[cv % A]);
          odd[cv % A] = SW::fma(v1, SW::load(k + 2 * cin + o), odd[cv % A]);
          odd[cv % A] = SW::fma(v2, SW::load(k + o), odd[cv % A]);
        }
      }
#pragma GCC unroll 4
      for (int j = 1; j < A; ++j) {
        even[0] = SW::add(even[0], even[j]);
        odd[0] = SW::add(odd[0], odd[j]);
      }
      out[std::ptrdiff_t(2 * i) * a.out.pixel_stride] = SW::hsum(even[0]) + a.bias;
      out[std::ptrdiff_t(2 * i + 1) * a.out.pixel_stride] = SW::hsum(odd[0]) + a.bias;
    }
  }
}

void transposed_conv(const TransposedConvArgs &a) {
  if (a.in.channels == 64 && a.out.width % 2 == 0)
    return transposed_pairs<64 / SW::W>(a);
  using V = typename SW::V;
  const int cin = a.in.channels;
  const int vectors = (cin + SW::W - 1) / SW::W;
  const int tail = cin - (vectors - 1) * SW::W;
  const typename SW::Mask tail_mask = SW::mask_first(tail);
  for (int y = 0; y < a.out.height; ++y) {
    // Taps with ky = y + 3 - 2 ty in [0, 5) (kernels/pfadn_layers.h).
    const int ty0 = y / 2, ty1 = (y + 3) / 2;
    float *out = a.out.at(0, y);
    for (int x = 0; x < a.out.width; ++x) {
      const int tx0 = x / 2, tx1 = (x + 3) / 2;
      V acc0 = SW::zero(), acc1 = SW::zero();
      for (int ty = ty0; ty <= ty1; ++ty) {
        const int ky = y + 3 - 2 * ty;
        for (int tx = tx0; tx <= tx1; ++tx) {
          const int kx = x + 3 - 2 * tx;
          const float *in = a.in.at(tx, ty);
          const float *k = a.kernel + std::ptrdiff_t(ky * 5 + kx) * cin;
          int cv = 0;
          for (; cv + 2 <= vectors - 1; cv += 2) {
            acc0 = SW::fma(SW::load(in + cv * SW::W), SW::load(k + cv * SW::W), acc0);
            acc1 = SW::fma(SW::load(in + (cv + 1) * SW::W), SW::load(k + (cv + 1) * SW::W), acc1);
          }
          for (; cv < vectors - 1; ++cv)
            acc0 = SW::fma(SW::load(in + cv * SW::W), SW::load(k + cv * SW::W), acc0);
          const float *in_tail = in + cv * SW::W, *k_tail = k + cv * SW::W;
          if (tail == SW::W)
            acc1 = SW::fma(SW::load(in_tail), SW::load(k_tail), acc1);
          else
            acc1 = SW::fma(SW::load(in_tail, tail_mask), SW::load(k_tail, tail_mask), acc1);
        }
      }
      out[x * a.out.pixel_stride] = SW::hsum(SW::add(acc0, acc1)) + a.bias;
    }
  }
}

