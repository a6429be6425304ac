#pragma once
// The one way to build a demosaicer: polard's pipeline and `polarctl demosaic` both call
// make_demosaicer() with DemosaicSettings (the [demosaic] keys, or polarctl's options),
// the kernels chosen at start-up and, optionally, the pool to run on.
#include <memory>
#include <string>
#include <vector>

#include "core/thread_pool.h"
#include "demosaic/demosaic_settings.h"
#include "demosaic/frame_demosaicer.h"
#include "kernels/kernel_set.h"

namespace polar {

// Every method make_demosaicer accepts: "pfadn", then the classical ones.
std::vector<std::string> demosaic_methods();
// The same as "pfadn, superpixel, bilinear, ..." for help texts and error messages.
std::string demosaic_method_list();
// Where the model shipped with polard lives (used when DemosaicSettings::model is empty):
// the installed copy (<prefix>/share/polard/models) if there is one, else the source tree's.
std::string default_model_path();

// The demosaicer `settings` ask for, computing with `kernels`, on `pool` (null: a pool
// of its own with settings.threads workers). Errors name what is wrong: an unknown
// method and the accepted ones, the model file and what is wrong with it, or a
// settings.precision that `kernels` cannot run (kernels::with_precision). The precision
// is the PFADN layers'; the classical methods compute in fp32 whatever it says.
Result<std::unique_ptr<FrameDemosaicer>> make_demosaicer(const DemosaicSettings &settings,
                                                         const kernels::KernelSet &kernels,
                                                         std::shared_ptr<ThreadPool> pool = nullptr);

} // namespace polar
