// client/batch_hdf5_guard.h
#include "batch_hdf5_guard.h"

#include <hdf5.h>

namespace polarctl {

std::unique_lock<std::mutex> batch_hdf5_guard() {
  static const bool threadsafe = [] {
    hbool_t ts = 0;
    return H5is_library_threadsafe(&ts) >= 0 && ts;
  }();
  static std::mutex mutex;
  return threadsafe ? std::unique_lock<std::mutex>() : std::unique_lock<std::mutex>(mutex);
}

} // namespace polarctl
