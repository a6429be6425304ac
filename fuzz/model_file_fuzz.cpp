// Model files: arbitrary bytes through parse_model() (demosaic/pfadn/model_file.h), what
// polard, --check-config and polarctl model run on a .pfadn file: size cap, magic, version,
// protobuf, dtype, shapes, data sizes, CRC-32s, then Model::validate(). A random mutation
// almost never keeps a tensor's CRC-32 right, which would leave the checks after it
// unreached; so an input that parses as a ModelFile is tried a second time with its CRCs
// recomputed. An accepted model must serialise again and read back.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <vector>

#include <google/protobuf/stubs/logging.h>

#include "demosaic/pfadn/model_file.h"
#include "polar/v1/model.pb.h"

namespace {

using polar::pfadn::parse_model;

void require(bool condition) {
  if (!condition)
    std::abort();
}

void check(std::span<const std::uint8_t> bytes) {
  auto model = parse_model(bytes, "fuzz.pfadn");
  if (!model.ok()) {
    require(!model.message().empty());
    return;
  }
  auto again = polar::pfadn::serialize_model(*model);
  require(again.ok());
  auto reread = parse_model(*again, "fuzz.pfadn (serialised again)");
  require(reread.ok() && reread->tensors.size() == model->tensors.size());
}

} // namespace

// Protobuf logs every invalid UTF-8 string it parses; at thousands of inputs a second that
// drowns the fuzzer's own output.
extern "C" int LLVMFuzzerInitialize(int *, char ***) {
  google::protobuf::SetLogHandler(nullptr);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  check(bytes);
  polar::v1::ModelFile file;
  if (size > polar::pfadn::kMaxModelFileBytes || !file.ParseFromArray(data, int(size)) || file.tensors_size() == 0)
    return 0;
  for (auto &t : *file.mutable_tensors())
    t.set_crc32(polar::pfadn::crc32(
        {reinterpret_cast<const std::uint8_t *>(t.data().data()), t.data().size()}));
  std::vector<std::uint8_t> fixed(file.ByteSizeLong());
  if (file.SerializeToArray(fixed.data(), int(fixed.size())))
    check(fixed);
  return 0;
}
