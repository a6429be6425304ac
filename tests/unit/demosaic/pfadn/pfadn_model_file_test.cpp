// Model files: round trip, and every kind of bad file rejected with a message that
// names the problem.
#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sys/stat.h>

#include "demosaic/pfadn/model_file.h"
#include "pfadn_test_support.h"
#include "polar/v1/model.pb.h"

namespace {

using namespace polar;
using namespace polar::pfadn;
using namespace pfadn_test;

std::string temp_path(const std::string &name) { return pfadn_test::temp_path("pfadn_model_file", name); }

std::vector<std::uint8_t> bytes_of(const Model &m) {
  auto b = serialize_model(m);
  EXPECT_TRUE(b.ok()) << b.message();
  return b ? *b : std::vector<std::uint8_t>{};
}

void write_bytes(const std::string &path, const std::vector<std::uint8_t> &bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char *>(bytes.data()), std::streamsize(bytes.size()));
}

// The message of loading `bytes` as a model file; "" when it loads.
std::string load_error(const std::vector<std::uint8_t> &bytes) {
  auto m = parse_model(bytes, "test.pfadn");
  return m ? "" : m.message();
}

// Edits the protobuf of a valid model and re-serialises it, bypassing validation.
template <typename Edit> std::vector<std::uint8_t> edited(const Model &m, Edit edit) {
  const auto bytes = bytes_of(m);
  polar::v1::ModelFile file;
  EXPECT_TRUE(file.ParseFromArray(bytes.data(), int(bytes.size())));
  edit(file);
  std::vector<std::uint8_t> out(file.ByteSizeLong());
  file.SerializeToArray(out.data(), int(out.size()));
  return out;
}

void fix_crc(polar::v1::ModelTensor &t) {
  t.set_crc32(crc32({reinterpret_cast<const std::uint8_t *>(t.data().data()), t.data().size()}));
}

polar::v1::ModelTensor *tensor(polar::v1::ModelFile &f, const std::string &name) {
  for (auto &t : *f.mutable_tensors())
    if (t.name() == name)
      return &t;
  ADD_FAILURE() << "no tensor " << name;
  return nullptr;
}

TEST(PfadnModelFile, Crc32MatchesZlib) {
  const char *text = "123456789";
  EXPECT_EQ(crc32({reinterpret_cast<const std::uint8_t *>(text), 9}), 0xCBF43926u);
}

TEST(PfadnModelFile, SaveLoadRoundTrip) {
  Model m = random_model(1);
  m.name = "round-trip";
  m.input_scale = 0.5f;
  m.mosaic_layout = MosaicPhase{1, 0};
  m.aolp_sign = 1;
  m.intensity_meaning = IntensityMeaning::HalfS0;
  m.provenance = {"src", "training", "2024-01-02", "SN123", "tool 1", "notes"};
  const std::string path = temp_path("round_trip.pfadn");
  ASSERT_TRUE(save_model_file(m, path).ok());
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  auto loaded = load_model_file(path);
  ASSERT_TRUE(loaded.ok()) << loaded.message();
  const Model &l = *loaded;
  EXPECT_EQ(l.name, m.name);
  EXPECT_EQ(l.architecture, m.architecture);
  EXPECT_EQ(l.architecture_version, m.architecture_version);
  EXPECT_EQ(l.input_scale, 0.5f);
  EXPECT_EQ(l.mosaic_layout, (MosaicPhase{1, 0}));
  EXPECT_EQ(l.aolp_sign, 1);
  EXPECT_EQ(l.intensity_meaning, IntensityMeaning::HalfS0);
  EXPECT_EQ(l.provenance.source, "src");
  EXPECT_EQ(l.provenance.training_data, "training");
  EXPECT_EQ(l.provenance.date, "2024-01-02");
  EXPECT_EQ(l.provenance.camera_serial, "SN123");
  EXPECT_EQ(l.provenance.tool, "tool 1");
  EXPECT_EQ(l.provenance.notes, "notes");
  ASSERT_EQ(l.tensors.size(), m.tensors.size());
  for (std::size_t i = 0; i < m.tensors.size(); ++i) {
    const Tensor *t = l.find(m.tensors[i].name);
    ASSERT_TRUE(t) << m.tensors[i].name;
    EXPECT_EQ(t->shape, m.tensors[i].shape);
    EXPECT_EQ(std::memcmp(t->data.data(), m.tensors[i].data.data(), t->data.size() * sizeof(float)), 0);
  }
  // The file starts with the magic: tag 0x0D, then "PFDN".
  const auto bytes = bytes_of(m);
  ASSERT_GE(bytes.size(), 5u);
  EXPECT_EQ(bytes[0], 0x0D);
  EXPECT_EQ(std::string(bytes.begin() + 1, bytes.begin() + 5), "PFDN");
}

TEST(PfadnModelFile, RejectsForeignEmptyAndMissingFiles) {
  EXPECT_NE(load_error({}).find("not a polard model file"), std::string::npos);
  const std::string text = "hello, this is not a model";
  EXPECT_NE(load_error({text.begin(), text.end()}).find("not a polard model file"), std::string::npos);
  auto missing = load_model_file(temp_path("does_not_exist.pfadn"));
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.message().find("does_not_exist.pfadn"), std::string::npos);
  EXPECT_NE(missing.message().find("cannot open model file"), std::string::npos) << missing.message();
}

TEST(PfadnModelFile, RejectsTruncatedFiles) {
  const auto bytes = bytes_of(random_model(2));
  for (std::size_t keep : {std::size_t(3), std::size_t(40), bytes.size() / 3, bytes.size() / 2, bytes.size() - 1}) {
    const std::vector<std::uint8_t> cut(bytes.begin(), bytes.begin() + std::ptrdiff_t(keep));
    const std::string e = load_error(cut);
    EXPECT_FALSE(e.empty()) << "kept " << keep;
    EXPECT_NE(e.find("test.pfadn"), std::string::npos) << e;
    const bool named = e.find("truncated") != std::string::npos || e.find("missing") != std::string::npos ||
                       e.find("not a polard model file") != std::string::npos ||
                       e.find("CRC-32") != std::string::npos || e.find("input_scaling") != std::string::npos;
    EXPECT_TRUE(named) << "kept " << keep << ": " << e;
  }
  // The same through a file on disk.
  const std::string path = temp_path("truncated.pfadn");
  write_bytes(path, std::vector<std::uint8_t>(bytes.begin(), bytes.begin() + std::ptrdiff_t(bytes.size() / 2)));
  auto loaded = load_model_file(path);
  ASSERT_FALSE(loaded.ok());
  EXPECT_NE(loaded.message().find(path), std::string::npos) << loaded.message();
}

TEST(PfadnModelFile, RejectsCorruptedData) {
  const Model m = random_model(3);
  auto bytes = bytes_of(m);
  // Find the bytes of one value of int.map2.kernel in the file and flip a bit of it.
  const Tensor *t = m.find("int.map2.kernel");
  ASSERT_TRUE(t);
  std::uint8_t pattern[8];
  std::memcpy(pattern, t->data.data() + 100, 8);
  auto it = std::search(bytes.begin(), bytes.end(), pattern, pattern + 8);
  ASSERT_NE(it, bytes.end());
  *it ^= 0x10;
  const std::string e = load_error(bytes);
  EXPECT_NE(e.find("int.map2.kernel"), std::string::npos) << e;
  EXPECT_NE(e.find("CRC-32"), std::string::npos) << e;
}

TEST(PfadnModelFile, RejectsWrongShapesSizesAndValues) {
  const Model m = random_model(4);
  // Wrong shape (data and checksum consistent with it): named with both shapes.
  std::string e = load_error(edited(m, [](auto &f) {
    auto *t = tensor(f, "int.map3.kernel");
    t->clear_shape();
    for (int d : {3, 3, 12, 8})
      t->add_shape(std::uint32_t(d));
    t->mutable_data()->resize(3 * 3 * 12 * 8 * sizeof(float));
    fix_crc(*t);
  }));
  EXPECT_NE(e.find("'int.map3.kernel' has shape [3,3,12,8], expected [3,3,12,12]"), std::string::npos) << e;

  e = load_error(edited(m, [](auto &f) {
    auto *t = tensor(f, "ang.conv1.bias");
    t->mutable_data()->resize(11 * sizeof(float));
    fix_crc(*t);
  }));
  EXPECT_NE(e.find("'ang.conv1.bias' has 44 data bytes"), std::string::npos) << e;

  e = load_error(edited(m, [](auto &f) {
    auto *t = tensor(f, "mconv1.r1c0.kernel");
    const float nan = std::numeric_limits<float>::quiet_NaN();
    std::memcpy(t->mutable_data()->data() + 8, &nan, 4);
    fix_crc(*t);
  }));
  EXPECT_NE(e.find("'mconv1.r1c0.kernel' has a non-finite value"), std::string::npos) << e;
  EXPECT_NE(e.find("flat index 2"), std::string::npos) << e;

  e = load_error(edited(m, [](auto &f) {
    auto *t = tensor(f, "int.deconv.bias");
    const float inf = std::numeric_limits<float>::infinity();
    std::memcpy(t->mutable_data()->data(), &inf, 4);
    fix_crc(*t);
  }));
  EXPECT_NE(e.find("'int.deconv.bias' has a non-finite value"), std::string::npos) << e;

  e = load_error(edited(m, [](auto &f) { f.mutable_tensors()->RemoveLast(); }));
  EXPECT_NE(e.find("'ang.head_v.bias' is missing"), std::string::npos) << e;

  e = load_error(edited(m, [](auto &f) {
    auto *t = f.add_tensors();
    *t = *tensor(f, "int.deconv.bias");
    t->set_name("extra.bias");
  }));
  EXPECT_NE(e.find("'extra.bias' is not part of architecture"), std::string::npos) << e;

  e = load_error(edited(m, [](auto &f) { *f.add_tensors() = *tensor(f, "int.deconv.bias"); }));
  EXPECT_NE(e.find("'int.deconv.bias' appears more than once"), std::string::npos) << e;

  e = load_error(edited(m, [](auto &f) { tensor(f, "int.map1.bias")->set_dtype(polar::v1::MODEL_TENSOR_DTYPE_UNSPECIFIED); }));
  EXPECT_NE(e.find("'int.map1.bias' has dtype 0"), std::string::npos) << e;
}

TEST(PfadnModelFile, RejectsWrongHeaderFields) {
  const Model m = random_model(5);
  auto expect = [&](auto edit, const std::string &needle) {
    const std::string e = load_error(edited(m, edit));
    EXPECT_NE(e.find(needle), std::string::npos) << "expected '" << needle << "' in: " << e;
  };
  expect([](auto &f) { f.set_format_version(2); }, "format version 2");
  expect([](auto &f) { f.set_architecture("unet"); }, "architecture 'unet' is not supported");
  expect([](auto &f) { f.set_architecture_version(2); }, "architecture version 2");
  expect([](auto &f) { f.set_aolp_sign(0); }, "AoLP sign 0");
  expect([](auto &f) { f.mutable_input_scaling()->set_scale(-1.0f); }, "input scale");
  expect([](auto &f) { f.clear_input_scaling(); }, "no input_scaling");
  expect([](auto &f) { f.set_intensity_meaning(polar::v1::MODEL_INTENSITY_MEANING_UNSPECIFIED); }, "intensity_meaning 0");
  expect([](auto &f) { f.mutable_mosaic_layout()->set_cell_angles_deg(0, 0); }, "mosaic layout [0,45,135,0]");
  expect([](auto &f) { f.set_magic(1234); }, "not a polard model file");
}

TEST(PfadnModelFile, RejectsOversizedFilesWithoutReadingThem) {
  const std::string path = temp_path("huge.pfadn");
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
  }
  std::filesystem::resize_file(path, kMaxModelFileBytes + 1); // sparse
  auto m = load_model_file(path);
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.message().find("limit"), std::string::npos) << m.message();
  std::filesystem::remove(path);
}

// Declared tensor sizes are capped before anything is allocated for them: a tensor that
// claims 2^40 elements (with no data) is refused by its shape.
TEST(PfadnModelFile, RejectsHugeDeclaredTensorsBeforeAllocating) {
  const Model m = random_model(6);
  auto with_shape = [&](std::vector<std::uint32_t> shape) {
    return load_error(edited(m, [&](auto &f) {
      auto *t = tensor(f, "int.map1.bias");
      t->clear_shape();
      for (std::uint32_t d : shape)
        t->add_shape(d);
    }));
  };
  std::string e = with_shape({1u << 20, 1u << 20});
  EXPECT_NE(e.find("tensor 'int.map1.bias' is too large"), std::string::npos) << e;
  e = with_shape({(1u << 20) + 1});
  EXPECT_NE(e.find("'int.map1.bias' has an invalid dimension 1048577"), std::string::npos) << e;
  e = with_shape({4, 0});
  EXPECT_NE(e.find("invalid dimension 0"), std::string::npos) << e;
}

// A FIFO or a directory given as the model is refused at once, by what it is (a FIFO must not
// hang the open or the read).
TEST(PfadnModelFile, RejectsFifosAndDirectories) {
  const std::string fifo = temp_path("fifo.pfadn");
  std::filesystem::remove(fifo);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const auto start = std::chrono::steady_clock::now();
  auto m = load_model_file(fifo);
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(2));
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.message().find("model file '" + fifo + "' is a FIFO; accepted: a regular file"), std::string::npos)
      << m.message();
  std::filesystem::remove(fifo);
  const std::string dir = std::filesystem::path(temp_path("x")).parent_path().string();
  auto d = load_model_file(dir);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.message().find("is a directory; accepted: a regular file"), std::string::npos) << d.message();
}

TEST(PfadnModelFile, RefusesToSaveAnInvalidModel) {
  Model m = random_model(6);
  m.tensors[3].shape = {1};
  auto s = save_model_file(m, temp_path("invalid.pfadn"));
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("cannot be saved"), std::string::npos);
  EXPECT_NE(s.message().find(m.tensors[3].name), std::string::npos) << s.message();
}

} // namespace
