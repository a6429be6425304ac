#pragma once
// The batch reads its input recording on one thread and writes its output recording on
// another (client/batch_runner.h). libhdf5 allows that only when built thread-safe (Debian's
// is: its own global lock); with a build that is not, this guard serialises the batch's HDF5
// calls instead of letting them corrupt the library's state.
#include <mutex>

namespace polarctl {

// Holds a process-wide lock when libhdf5 is not thread-safe; holds nothing otherwise.
std::unique_lock<std::mutex> batch_hdf5_guard();

} // namespace polarctl
