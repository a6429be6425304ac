#pragma once
// What to demosaic with: the [demosaic] keys of a config file (config/polard.conf.example)
// and the options of `polarctl demosaic`, in one type that demosaic_factory.h builds from.
#include <string>

#include "kernels/precision.h"

namespace polar {

struct DemosaicSettings {
  std::string method = "bilinear"; // "pfadn" or a classical method (demosaic_methods())
  std::string model;               // pfadn: model file; empty = the model shipped with polard
  int threads = 0;                 // worker threads; 0 = one per core
  int tile = 320;                  // pfadn: tile edge in pixels (even, 8..8192; why 320: pfadn/engine.h)
  kernels::Precision precision = kernels::Precision::Fp32; // pfadn: the layers' arithmetic
};

} // namespace polar
