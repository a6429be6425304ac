#pragma once
// The batch loop of polarctl demosaic --output: every frame of a source through a
// FrameDemosaicer into a sink, at the demosaicer's full speed. Three things overlap: a
// reader thread reads and normalises the next frames, the demosaicer's pool computes (for
// PFADN the tiles of frame n+1 start while frame n's last tiles run), and the calling
// thread writes finished frames in order. At most `slots` frames are in flight, so memory
// is bounded (a slot at 2448x2048 is ~130 MB: codes, mosaic and five planes).
#include <cstdint>
#include <functional>

#include "batch_sink.h"
#include "batch_source.h"
#include "demosaic/frame_demosaicer.h"

namespace polarctl {

struct BatchProgress {
  std::uint64_t done = 0;  // frames in the output (earlier runs included)
  std::uint64_t total = 0; // frames the output will have when this run ends
  std::uint64_t this_run = 0;
  double elapsed_s = 0;
  double fps() const { return elapsed_s > 0 ? double(this_run) / elapsed_s : 0; }
  double eta_s() const { return fps() > 0 ? double(total - done) / fps() : 0; }
};

struct BatchRunOptions {
  std::uint64_t max_frames = 0; // at most this many frames in this run (0: every remaining one)
  int slots = 4;                // frames in flight: reading, computing (two overlap), writing
  // Polled between frames: true stops reading; the frames in flight are still written.
  std::function<bool()> stop_requested;
  std::function<void(const BatchProgress &)> progress; // after each written frame
  // Runs after each frame's demosaic, on the worker that finished it (so frames overlap in
  // it as in the demosaic), before the frame is written: e.g. the confidence planes. An error
  // fails the frame like a demosaic error.
  std::function<polar::Status(const BatchFrame &frame, const polar::ImageF &mosaic, polar::PolarPlanes &planes)>
      after_demosaic;
};

struct BatchResult {
  std::uint64_t written = 0; // frames this run
  double seconds = 0;        // wall time of this run, first read to last write
  // Wall time the reader spent reading and normalising frames, and the writer writing them:
  // what the batch adds to the demosaicer's own time (it overlaps the computing, but on a
  // machine whose cores all compute it takes CPU from the workers).
  double read_seconds = 0, write_seconds = 0;
  bool finished = false;     // every input frame is in the output
  bool stopped = false;      // stop_requested ended it early
};

// Runs from sink.frames_done(). Stops at the first read, compute or write error (the frames
// before it are in the output, which stays resumable) and returns it; finishes the sink with
// complete = result.finished either way.
polar::Result<BatchResult> run_batch(const BatchSource &source, BatchSink &sink, polar::FrameDemosaicer &demosaicer,
                                     const BatchRunOptions &options);

} // namespace polarctl
