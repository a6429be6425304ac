#pragma once
// A plane-to-plane homography H (3x3, row-major): (x, y, w)^T = H (u, v, 1)^T maps screen
// coordinates (u, v) to sensor coordinates (x / w, y / w); both with pixel (i, j)'s centre
// at (i + 0.5, j + 0.5) (docs/lcd-calibration.md, "Conventions").
#include <array>
#include <optional>

namespace polar::scene {

struct Homography {
  std::array<double, 9> m{1, 0, 0, 0, 1, 0, 0, 0, 1};

  double operator()(int row, int col) const { return m[std::size_t(row * 3 + col)]; }
  double determinant() const;
  // |det| over the product of the rows' norms (Hadamard's ratio, in [0, 1]): how far from
  // singular the matrix is, independent of its scale.
  double conditioning() const;
  // The inverse (up to scale, exact in double arithmetic), nullopt if the determinant is 0.
  std::optional<Homography> inverse() const;
  // w of the image of screen point (u, v): its sign says on which side of the horizon it is.
  double w_at(double u, double v) const { return m[6] * u + m[7] * v + m[8]; }
};

} // namespace polar::scene
