#pragma once
// The products of demosaicing one frame, all at full resolution, in the units of
// docs/architecture.md ("Units"): S0/S1/S2 in normalised input units (pixel values in [0,1] of full
// scale, so S0 in [0,2]); AoLP in radians in [-pi/2, pi/2) measured from the 0° filter
// axis; DoLP in [0,1].
#include "core/image.h"

namespace polar {

struct PolarPlanes {
  ImageF s0;
  ImageF s1;
  ImageF s2;
  ImageF aolp;
  ImageF dolp;
  // Per-pixel confidence, empty unless asked for (demosaic/confidence_planes.h): the
  // ValidityBit flags, and the AoLP standard deviation in radians.
  ImageU8 validity;
  ImageF aolp_sigma;

  // The five planes every method fills; the confidence planes keep their size.
  void resize(int width, int height) {
    for (ImageF *p : {&s0, &s1, &s2, &aolp, &dolp})
      p->resize(width, height);
  }
  int width() const { return s0.width(); }
  int height() const { return s0.height(); }
};

} // namespace polar
