#pragma once
// Import of the PFADN authors' Keras HDF5 weight files (model.save_weights() format, or a
// full model.save() file with a model_weights group) through the HDF5 C library.
//
// Layer mapping (the layer names differ from one of the authors' files to another):
//  - "<b>_cb<k>_conv" are the mosaiced convs of block b; the parity each one serves is
//    read from its mask layer "<b>_cb<k>_mask<r><c>" in the file's layer list (falling
//    back to the paper's M_{2r+c}: r = k / 2, c = k % 2);
//  - the eleven "conv2d[_N]" layers, ordered by their numeric suffix (none = 0), which
//    follows the order the model code created them: intensity 1x1, four 3x3, 1x1, then
//    angle 1x1, 3x3, 3x3 to 8, head u, head v (the file's layer_names attribute is in
//    graph order and interleaves the branches, so it is not used for this);
//  - the one "conv2d_transpose[_N]".
// Every kernel and bias shape is checked against network.h; an unexpected layer with
// weights, a missing one, or a shape mismatch is an error naming the Keras layer.
//
// Two properties of the weights are not in the file: what the intensity output means
// (S0 or S0/2) and the AoLP sign. When the options leave them open, the importer
// measures them by running the imported network on synthetic flat-field mosaics
// (unpolarised at several levels, and polarised at several known angles) and fails if
// the answer is not clear-cut.
#include <optional>
#include <string>
#include <vector>

#include "core/mosaic_phase.h"
#include "core/status.h"
#include "demosaic/pfadn/model.h"

namespace polar::pfadn {

struct KerasImportOptions {
  std::string name;                                  // default: the file name without .h5
  std::optional<IntensityMeaning> intensity_meaning; // default: measured
  std::optional<int> aolp_sign;                      // default: measured
  float input_scale = 1.0f;                          // the authors fed uint8 / 255
  MosaicPhase mosaic_layout{};                       // the authors used the sensor's phase
  Provenance provenance; // empty fields get defaults (source, date, tool, training data)
};

struct KerasImportReport {
  std::vector<std::string> mapping;   // one line per layer: Keras name -> our name, shape
  double intensity_ratio = 0.0;       // raw intensity / S0 measured on flat fields
  double aolp_error_deg_minus = 0.0;  // mean |error| with sign -1 on the polarised fields
  double aolp_error_deg_plus = 0.0;   // ... with sign +1
  std::vector<std::string> notes;     // what was measured or assumed, for the user
};

Result<Model> import_keras_h5(const std::string &path, const KerasImportOptions &options = {},
                              KerasImportReport *report = nullptr);

// The measurements behind the defaults above, on an already built model (its own
// intensity meaning and sign are ignored).
struct FlatFieldMeasurement {
  double intensity_ratio = 0.0;
  double aolp_error_deg_minus = 0.0;
  double aolp_error_deg_plus = 0.0;
};
Result<FlatFieldMeasurement> measure_flat_fields(const Model &model);

} // namespace polar::pfadn
