#include "record_hdf5.h"

#include <unistd.h>

#include <cstdio>
#include <iostream>

#include "recorded_frame.h"
#include "recording/frame_recorder.h"
#include "sequence_gaps.h"
#include "stop_signal.h"

namespace polarctl {

namespace rec = polar::recording;

bool is_hdf5_output(const std::string &path) {
  auto ends = [&](const std::string &suffix) {
    return path.size() > suffix.size() && path.compare(path.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  return ends(".h5") || ends(".hdf5");
}

namespace {

int plane_index(const polar::v1::FrameHeader &h, polar::v1::PlaneKind kind) {
  for (int i = 0; i < h.planes_size(); ++i)
    if (h.planes(i).kind() == kind)
      return i;
  return -1;
}

// The --planes planes of one message, checked against the raw mosaic's size.
polar::Result<std::vector<std::vector<float>>> recorded_planes(const std::vector<RecordedPlane> &wanted,
                                                               const PublishedFrame &frame, const RawCodes &codes,
                                                               const std::string &topic) {
  std::vector<std::vector<float>> out;
  out.reserve(wanted.size());
  for (const RecordedPlane &p : wanted) {
    const int at = plane_index(frame.header, p.kind);
    if (at < 0)
      return polar::Status::error("the messages on " + topic + " carry no " + p.name + " plane (--planes); add it to " +
                                  "[publish] planes= in polard's config and restart it");
    const auto &d = frame.header.planes(at);
    if (d.width() != std::uint32_t(codes.width) || d.height() != std::uint32_t(codes.height))
      return polar::Status::error("plane " + p.name + " is " + std::to_string(d.width()) + "x" +
                                  std::to_string(d.height()) + " but the raw mosaic " + std::to_string(codes.width) +
                                  "x" + std::to_string(codes.height) +
                                  "; --planes records only planes of the raw mosaic's size (not a preview or "
                                  "downscaled stream)");
    auto values = plane_values(p.name, d, frame.planes[std::size_t(at)]);
    if (!values.ok())
      return values.status();
    out.push_back(std::move(*values));
  }
  return out;
}


void print_progress(const rec::FrameRecorder::Stats &s, double seconds) {
  std::fprintf(stderr, "\rrecording: %llu frames, %.1f fps, %llu lost, queue %zu/%zu   ",
               static_cast<unsigned long long>(s.written), seconds > 0 ? double(s.written) / seconds : 0.0,
               static_cast<unsigned long long>(s.lost), s.queue_depth, s.capacity);
  std::fflush(stderr);
}

} // namespace

rec::RecordingInfo recording_info(const polar::v1::FrameHeader &h, const RawCodes &codes, std::string source,
                                  const rec::Compression &compression) {
  rec::RecordingInfo info;
  info.source = std::move(source);
  info.camera_serial = h.camera_serial();
  info.camera_vendor = h.camera_vendor();
  info.camera_model = h.camera_model();
  info.pixel_format = h.pixel_format();
  info.pixel_bits = codes.bits;
  info.width = codes.width;
  info.height = codes.height;
  info.compression = compression;
  return info;
}

rec::FrameRecord frame_record(const polar::v1::FrameHeader &h, std::uint64_t lost_before) {
  rec::FrameRecord r;
  r.frame_id = h.frame_id();
  r.sequence = h.sequence();
  // The publisher's start time changes exactly when polard restarts: the session of the stream.
  r.session = h.publisher_start_ns();
  r.timestamp_ns = h.timestamp_ns();
  r.host_timestamp_ns = h.host_timestamp_ns();
  r.exposure_us = h.exposure_us();
  r.gain_db = h.gain_db();
  r.phase = polar::MosaicPhase{std::uint8_t(h.mosaic_phase().dx() & 1), std::uint8_t(h.mosaic_phase().dy() & 1)};
  r.lost_before = lost_before;
  return r;
}

int record_to_hdf5(const Hdf5RecordOptions &o, FrameSubscriber &subscriber, const std::string &topic) {
  const StopSignal stop;
  SequenceTracker tracker;
  std::unique_ptr<rec::FrameRecorder> recorder;
  rec::RecordingInfo info;
  std::uint64_t offered = 0;
  bool interrupted = false, failed = false, received = false;
  using clock = std::chrono::steady_clock;
  clock::time_point first{}, last_progress{};

  for (;;) {
    if (o.frames && offered >= std::uint64_t(*o.frames))
      break;
    if (recorder && o.seconds && clock::now() - first >= std::chrono::duration<double>(*o.seconds))
      break;
    auto frame = subscriber.next(o.timeout);
    if (stop.requested()) {
      interrupted = true;
      break;
    }
    if (!frame.ok()) {
      std::cerr << (o.progress ? "\n" : "") << "polarctl record: " << frame.message() << "\n";
      failed = true;
      break;
    }
    received = true;
    const auto &h = frame->header;
    const int raw_at = plane_index(h, polar::v1::PLANE_KIND_RAW);
    if (raw_at < 0) {
      std::cerr << "polarctl record: the messages on " << topic << " carry no raw plane; add raw to [publish] planes= "
                << "in polard's config and restart it\n";
      failed = true;
      break;
    }
    auto codes = raw_codes(h, h.planes(raw_at), frame->planes[std::size_t(raw_at)]);
    if (!codes.ok()) {
      std::cerr << "polarctl record: " << codes.message() << "\n";
      failed = true;
      break;
    }
    auto planes = recorded_planes(o.planes, *frame, *codes, topic);
    if (!planes.ok()) {
      std::cerr << (o.progress ? "\n" : "") << "polarctl record: " << planes.message() << "\n";
      failed = true;
      break;
    }

    if (!recorder) {
      info = recording_info(h, *codes, "polarctl record", o.compression);
      info.config = o.config;
      for (const RecordedPlane &p : o.planes)
        info.planes.push_back(p.name);
      auto writer = rec::RecordingWriter::create(o.path, info);
      if (!writer.ok()) {
        std::cerr << "polarctl record: " << writer.message() << "\n";
        return 1;
      }
      recorder = rec::FrameRecorder::start(std::move(*writer), o.queue_frames);
      first = clock::now();
    } else if (codes->width != info.width || codes->height != info.height || codes->bits != info.pixel_bits ||
               h.pixel_format() != info.pixel_format) {
      std::cerr << (o.progress ? "\n" : "") << "polarctl record: the stream changed from " << info.pixel_format << " "
                << info.width << "x" << info.height << " to " << h.pixel_format() << " " << codes->width << "x"
                << codes->height << "; a recording holds one format and size: stopped\n";
      failed = true;
      break;
    }

    std::uint64_t lost_before = 0;
    if (auto event = tracker.check(h)) {
      if (!o.progress)
        std::cout << event->text() << std::endl;
      if (event->kind == SequenceEvent::Kind::Lost) {
        recorder->note_loss({event->after_sequence, event->missing, rec::LossCause::SequenceGap});
        lost_before = event->missing;
      } else {
        // A restarted polard numbers from 1 again: what it sent before this frame is lost to us.
        const std::uint64_t missing = h.sequence() > 0 ? h.sequence() - 1 : 0;
        recorder->note_loss({event->after_sequence, missing, rec::LossCause::SourceRestarted});
        lost_before = missing;
      }
    }
    recorder->offer(frame_record(h, lost_before), std::move(codes->codes), std::move(*planes));
    ++offered;
    if (recorder->stats().failed()) {
      failed = true;
      break;
    }
    if (o.progress && clock::now() - last_progress > std::chrono::milliseconds(500)) {
      last_progress = clock::now();
      print_progress(recorder->stats(), std::chrono::duration<double>(last_progress - first).count());
    }
  }

  if (!recorder) {
    std::cerr << "polarctl record: " << (received ? "nothing recorded; " : "no frame arrived; ") << o.path
              << " was not created\n";
    return 1;
  }
  const bool complete = !interrupted && !failed;
  const polar::Status finished = recorder->finish(complete);
  const auto s = recorder->stats();
  const double seconds = std::chrono::duration<double>(clock::now() - first).count();
  if (o.progress) {
    print_progress(s, seconds);
    std::fputc('\n', stderr);
  }
  if (!finished.ok()) {
    std::cerr << "polarctl record: writing stopped: " << finished.message() << "\n";
    failed = true;
  }
  std::cout << "recorded " << s.written << " frame(s) of " << topic << " to " << o.path << " ("
            << info.compression.name() << "), " << s.lost << " lost (" << s.queue_full << " to a full writer queue, "
            << tracker.lost() << " in sequence gaps); write ms p50 " << s.write_ms_median << ", p99 " << s.write_ms_p99
            << (complete ? "" : "; marked incomplete") << "\n";
  if (interrupted)
    std::cerr << "polarctl record: stopped by a signal after " << s.written << " frame(s); " << o.path
              << " is readable up to its last complete frame\n";
  if (failed)
    return 1;
  return interrupted && (o.frames || o.seconds) ? 1 : 0;
}

} // namespace polarctl
