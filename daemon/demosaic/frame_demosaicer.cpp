#include "demosaic/frame_demosaicer.h"

#include <future>

namespace polar {

Status FrameDemosaicer::run(const ImageF &mosaic, MosaicPhase phase, PolarPlanes &out) {
  std::promise<Status> result;
  std::future<Status> finished = result.get_future();
  submit(mosaic, phase, out, [&result](Status s) { result.set_value(std::move(s)); });
  return finished.get();
}

} // namespace polar
