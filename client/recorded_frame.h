#pragma once
// One recorded frame on disk, in the recorded-frame layout that training/recorded.py reads
// (docs/training.md, "Fine-tuning on recorded data"):
//   DIR/frameNNNNNN/mosaic.png   the raw mosaic as 16-bit sensor codes
//   DIR/frameNNNNNN/meta.json    {"bits": pixel bits, "phase": "dx,dy", "topic": ..., "header": FrameHeader}
// Ground truth (truth_s0.tiff, truth_aolp.tiff, ...) is not something a camera delivers;
// it is added to these directories by whoever has it before fine-tuning.
#include <cstdint>
#include <string>
#include <vector>
#include <zmq.hpp>

#include "core/status.h"
#include "polar/v1/frame.pb.h"

namespace polarctl {

// "frame000001" for index 1.
std::string recorded_frame_name(std::uint64_t index);

// Sensor codes of a RAW plane part: round(physical * (2^bits - 1)) with bits = the
// header's pixel_bits (8 for a U8 plane), so a U16 plane's codes come out unchanged.
// A plane over the image pixel cap (core/image_header.h, kDefaultMaxImagePixels) is refused,
// so a recording holds only frames polarctl demosaic reads back with its default cap.
struct RawCodes {
  int width = 0, height = 0, bits = 0;
  std::vector<std::uint16_t> codes;
};
polar::Result<RawCodes> raw_codes(const polar::v1::FrameHeader &header, const polar::v1::PlaneDescriptor &raw,
                                  const zmq::message_t &part);

// Physical values (stored * scale + offset, proto/polar/v1/frame.proto) of a published plane
// part as float32, row-major, for /planes/<name> of a recording. `name` is for the errors: an
// unknown dtype, a part or byte_size that is not width*height*sizeof(dtype), an empty plane or
// one over the image pixel cap, a scale of 0 or a non-finite scale/offset.
polar::Result<std::vector<float>> plane_values(const std::string &name, const polar::v1::PlaneDescriptor &descriptor,
                                               const zmq::message_t &part);

// Writes DIR/<name>/mosaic.png and meta.json (the directory is created), each to a
// temporary name renamed into place once both are written (core/staged_files.h): a failed
// write leaves neither.
polar::Status write_recorded_frame(const std::string &dir, const std::string &name, const std::string &topic,
                                   const polar::v1::FrameHeader &header, const RawCodes &raw);

// JSON string literal of `text` (quotes included).
std::string json_string(const std::string &text);

} // namespace polarctl
