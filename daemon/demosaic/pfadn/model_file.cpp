#include "demosaic/pfadn/model_file.h"

#include <array>
#include <bit>
#include <cstring>

#include "core/input_file.h"
#include "core/staged_files.h"
#include "polar/v1/model.pb.h"

namespace polar::pfadn {

static_assert(std::endian::native == std::endian::little,
              "model tensors are stored little-endian; add byte swapping for this platform");

std::uint32_t crc32(std::span<const std::uint8_t> bytes) {
  static const std::array<std::uint32_t, 256> table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k)
        c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::uint8_t b : bytes)
    c = table[(c ^ b) & 0xFF] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

namespace {

Status fail(const std::string &origin, const std::string &what) {
  return Status::error("model file '" + origin + "': " + what);
}

Result<MosaicPhase> layout_from_angles(const polar::v1::ModelMosaicLayout &layout) {
  std::string given;
  for (int i = 0; i < layout.cell_angles_deg_size(); ++i)
    given += (i ? "," : "") + std::to_string(layout.cell_angles_deg(i));
  if (layout.cell_angles_deg_size() == 4) {
    static constexpr int degrees[] = {0, 45, 90, 135};
    for (std::uint8_t dy = 0; dy < 2; ++dy)
      for (std::uint8_t dx = 0; dx < 2; ++dx) {
        const MosaicPhase p{dx, dy};
        bool match = true;
        for (int i = 0; i < 4; ++i)
          match = match && int(layout.cell_angles_deg(i)) == degrees[int(p.filter_at(i & 1, i >> 1))];
        if (match)
          return p;
      }
  }
  return Status::error("mosaic layout [" + given +
                       "] is not an IMX250MZR 2x2 cell; expected 4 angles (x0y0, x1y0, x0y1, x1y1) such as "
                       "[90,45,135,0]");
}

void angles_from_layout(MosaicPhase p, polar::v1::ModelMosaicLayout &out) {
  static constexpr unsigned degrees[] = {0, 45, 90, 135};
  out.clear_cell_angles_deg();
  for (int i = 0; i < 4; ++i)
    out.add_cell_angles_deg(degrees[int(p.filter_at(i & 1, i >> 1))]);
}

} // namespace

Result<Model> parse_model(std::span<const std::uint8_t> bytes, const std::string &origin) {
  if (bytes.size() > kMaxModelFileBytes)
    return fail(origin, "is " + std::to_string(bytes.size()) + " bytes, more than the limit of " +
                            std::to_string(kMaxModelFileBytes) + " bytes for a model file");
  // Field 1 (fixed32 magic) is serialised first: tag byte 0x0D, then the magic.
  std::uint32_t magic = 0;
  if (bytes.size() >= 5 && bytes[0] == 0x0D)
    std::memcpy(&magic, bytes.data() + 1, 4);
  if (magic != kModelFileMagic)
    return fail(origin, "is not a polard model file (it does not start with the PFDN magic)");

  polar::v1::ModelFile file;
  if (!file.ParseFromArray(bytes.data(), int(bytes.size())))
    return fail(origin, "is truncated or corrupted (its " + std::to_string(bytes.size()) +
                            " bytes do not parse as a polar.v1.ModelFile message)");
  if (file.magic() != kModelFileMagic)
    return fail(origin, "is not a polard model file (wrong magic)");
  if (file.format_version() != kModelFileFormatVersion)
    return fail(origin, "has format version " + std::to_string(file.format_version()) +
                            "; this build reads version " + std::to_string(kModelFileFormatVersion));

  Model m;
  m.name = file.name();
  m.architecture = file.architecture();
  m.architecture_version = file.architecture_version();
  if (!file.has_input_scaling())
    return fail(origin, "has no input_scaling");
  m.input_scale = file.input_scaling().scale();
  auto layout = layout_from_angles(file.mosaic_layout());
  if (!layout)
    return fail(origin, layout.message());
  m.mosaic_layout = *layout;
  m.aolp_sign = file.aolp_sign();
  switch (file.intensity_meaning()) {
  case polar::v1::MODEL_INTENSITY_MEANING_S0: m.intensity_meaning = IntensityMeaning::S0; break;
  case polar::v1::MODEL_INTENSITY_MEANING_HALF_S0: m.intensity_meaning = IntensityMeaning::HalfS0; break;
  default:
    return fail(origin, "intensity_meaning " + std::to_string(int(file.intensity_meaning())) +
                            " is not one of S0 (1), HALF_S0 (2)");
  }
  const auto &p = file.provenance();
  m.provenance = {p.source(), p.training_data(), p.date(), p.camera_serial(), p.tool(), p.notes()};

  for (const auto &t : file.tensors()) {
    if (t.dtype() != polar::v1::MODEL_TENSOR_DTYPE_F32_LE)
      return fail(origin, "tensor '" + t.name() + "' has dtype " + std::to_string(int(t.dtype())) +
                              "; only F32_LE (1) is supported");
    Tensor out;
    out.name = t.name();
    std::size_t count = 1;
    for (std::uint32_t d : t.shape()) {
      if (d == 0 || d > (1u << 20))
        return fail(origin, "tensor '" + t.name() + "' has an invalid dimension " + std::to_string(d));
      out.shape.push_back(int(d));
      count *= d;
      if (count > kMaxModelFileBytes)
        return fail(origin, "tensor '" + t.name() + "' is too large");
    }
    if (t.data().size() != count * sizeof(float))
      return fail(origin, "tensor '" + t.name() + "' has " + std::to_string(t.data().size()) +
                              " data bytes, its shape needs " + std::to_string(count * sizeof(float)));
    const auto *raw = reinterpret_cast<const std::uint8_t *>(t.data().data());
    if (crc32({raw, t.data().size()}) != t.crc32())
      return fail(origin, "tensor '" + t.name() + "' fails its CRC-32 check (the file is corrupted)");
    out.data.resize(count);
    std::memcpy(out.data.data(), raw, t.data().size());
    m.tensors.push_back(std::move(out));
  }
  if (Status s = m.validate(); !s)
    return fail(origin, s.message());
  return m;
}

Result<Model> load_model_file(const std::string &path) {
  auto file = InputFile::open(path, "model file");
  if (!file.ok())
    return file.status();
  auto bytes = file->read_all(kMaxModelFileBytes);
  if (!bytes.ok())
    return bytes.status();
  return parse_model(*bytes, path);
}

Result<std::vector<std::uint8_t>> serialize_model(const Model &model) {
  if (Status s = model.validate(); !s)
    return Status::error("model '" + model.name + "' cannot be saved: " + s.message());
  polar::v1::ModelFile file;
  file.set_magic(kModelFileMagic);
  file.set_format_version(kModelFileFormatVersion);
  file.set_name(model.name);
  file.set_architecture(model.architecture);
  file.set_architecture_version(model.architecture_version);
  file.mutable_input_scaling()->set_scale(model.input_scale);
  angles_from_layout(model.mosaic_layout, *file.mutable_mosaic_layout());
  file.set_aolp_sign(model.aolp_sign);
  file.set_intensity_meaning(model.intensity_meaning == IntensityMeaning::HalfS0
                                 ? polar::v1::MODEL_INTENSITY_MEANING_HALF_S0
                                 : polar::v1::MODEL_INTENSITY_MEANING_S0);
  auto *p = file.mutable_provenance();
  p->set_source(model.provenance.source);
  p->set_training_data(model.provenance.training_data);
  p->set_date(model.provenance.date);
  p->set_camera_serial(model.provenance.camera_serial);
  p->set_tool(model.provenance.tool);
  p->set_notes(model.provenance.notes);
  for (const Tensor &t : model.tensors) {
    auto *out = file.add_tensors();
    out->set_name(t.name);
    for (int d : t.shape)
      out->add_shape(std::uint32_t(d));
    out->set_dtype(polar::v1::MODEL_TENSOR_DTYPE_F32_LE);
    out->set_data(t.data.data(), t.data.size() * sizeof(float));
    out->set_crc32(crc32({reinterpret_cast<const std::uint8_t *>(t.data.data()), t.data.size() * sizeof(float)}));
  }
  std::vector<std::uint8_t> bytes(file.ByteSizeLong());
  if (!file.SerializeToArray(bytes.data(), int(bytes.size())))
    return Status::error("model '" + model.name + "' could not be serialised");
  return bytes;
}

Status save_model_file(const Model &model, const std::string &path) {
  auto bytes = serialize_model(model);
  if (!bytes)
    return bytes.status();
  return write_file_atomically(path, *bytes);
}

} // namespace polar::pfadn
