#pragma once
// Reading and writing model files (proto/polar/v1/model.proto). Reading checks, in this
// order, everything a damaged or foreign file can get wrong — size limit, magic, format
// version, protobuf structure, dtype, data sizes, checksums — and then Model::validate();
// the error names the file and the first problem found.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/status.h"
#include "demosaic/pfadn/model.h"

namespace polar::pfadn {

inline constexpr std::uint32_t kModelFileMagic = 0x4E444650; // "PFDN" little-endian
inline constexpr std::uint32_t kModelFileFormatVersion = 1;
// A PFADN model is ~70 KB; anything much larger is not one (and is not read into memory).
inline constexpr std::size_t kMaxModelFileBytes = 64u << 20;

// `origin` (e.g. the path) only prefixes error messages.
Result<Model> parse_model(std::span<const std::uint8_t> bytes, const std::string &origin);
Result<Model> load_model_file(const std::string &path);

// Validates, then serialises. Tensor data is written little-endian with its CRC-32.
Result<std::vector<std::uint8_t>> serialize_model(const Model &model);
// Writes to a temporary file next to `path` and renames it into place.
Status save_model_file(const Model &model, const std::string &path);

// CRC-32 as zlib's crc32() (IEEE 802.3 polynomial, reflected), exposed for tests.
std::uint32_t crc32(std::span<const std::uint8_t> bytes);

} // namespace polar::pfadn
