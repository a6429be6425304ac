#pragma once
// Builds the demosaicer a config or command line asks for: a classical method by name,
// or PFADN with a model file (the shipped default when none is given).
#include <memory>
#include <string>
#include <vector>

#include "demosaic/demosaicer.h"

namespace polar {

struct DemosaicSettings {
  std::string method = "bilinear";
  std::string model_path; // pfadn only; empty = shipped default
  int threads = 0;        // pfadn worker threads; 0 = all cores
  int tile_size = 128;    // pfadn tile edge in pixels
};

// Every method make_demosaicer accepts: "pfadn", then the classical ones.
std::vector<std::string> demosaic_methods();
// The same as "pfadn, superpixel, bilinear, ..." for help texts and error messages.
std::string demosaic_method_list();
// Where the model shipped with polard lives (used when [demosaic] model is empty): the
// installed copy (<prefix>/share/polard/models) if there is one, else the source tree's.
std::string default_model_path();
Result<std::unique_ptr<Demosaicer>> make_demosaicer(const DemosaicSettings &settings);

} // namespace polar
