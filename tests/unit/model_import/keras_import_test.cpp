// Import of Keras HDF5 weight files: the authors' three published files, and synthetic
// files written here that exercise the layer mapping and its error messages.
#include <gtest/gtest.h>

#include <hdf5.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "model_import/keras_import.h"
#include "demosaic/pfadn/model_file.h"
#include "pfadn_test_support.h"

namespace {

using namespace polar;
using namespace polar::pfadn;
using namespace pfadn_test;

std::string temp_path(const std::string &name) { return pfadn_test::temp_path("pfadn_keras_import", name); }

// Reads one float dataset of an HDF5 file (an independent check of the importer).
std::vector<float> read_h5(const std::string &file, const std::string &dataset) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t d = H5Dopen2(f, dataset.c_str(), H5P_DEFAULT);
  const hid_t s = H5Dget_space(d);
  std::vector<float> v(std::size_t(H5Sget_simple_extent_npoints(s)));
  H5Dread(d, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Sclose(s);
  H5Dclose(d);
  H5Fclose(f);
  return v;
}

class PfadnAuthorsFiles : public ::testing::Test {
protected:
  void SetUp() override { PFADN_REQUIRE_SHARED(models_dir() / "PFADN_mitsuba_weights.h5"); }
};

TEST_F(PfadnAuthorsFiles, AllThreeImportWithMeasuredMeaningAndSign) {
  struct Expect {
    std::string stem;
    IntensityMeaning meaning;
    std::string first_conv, head_u, last_conv;
  };
  for (const Expect &e :
       {Expect{"PFADN_mitsuba_weights", IntensityMeaning::HalfS0, "conv2d_44", "conv2d_53", "conv2d_54"},
        Expect{"PFADN_camera_model_14_11", IntensityMeaning::S0, "conv2d", "conv2d_9", "conv2d_10"},
        Expect{"PFADN_synth_only", IntensityMeaning::S0, "conv2d_22", "conv2d_31", "conv2d_32"}}) {
    SCOPED_TRACE(e.stem);
    const std::string path = (models_dir() / (e.stem + ".h5")).string();
    KerasImportReport report;
    auto m = import_keras_h5(path, {}, &report);
    ASSERT_TRUE(m.ok()) << m.message();
    EXPECT_TRUE(m->validate().ok());
    EXPECT_EQ(m->name, e.stem);
    EXPECT_EQ(m->intensity_meaning, e.meaning);
    EXPECT_EQ(m->aolp_sign, -1); // the authors trained on negative AoLP
    EXPECT_EQ(m->mosaic_layout, MosaicPhase{});
    EXPECT_FALSE(m->provenance.training_data.empty());
    EXPECT_NE(m->provenance.source.find(e.stem + ".h5"), std::string::npos);
    EXPECT_EQ(m->provenance.date.size(), 10u);
    EXPECT_LT(report.aolp_error_deg_minus, 5.0);
    EXPECT_GT(report.aolp_error_deg_plus, 30.0);
    ASSERT_EQ(report.mapping.size(), std::size_t(kLayerCount));
    EXPECT_EQ(report.mapping[kIntShrink].rfind(e.first_conv + " -> int.shrink", 0), 0u) << report.mapping[kIntShrink];
    EXPECT_EQ(report.mapping[kAngHeadV].rfind(e.last_conv + " -> ang.head_v", 0), 0u) << report.mapping[kAngHeadV];

    // The weights are the file's own, bit for bit (dataset paths as h5py lists them).
    const std::string sfx = e.stem == "PFADN_mitsuba_weights" ? "_4" : e.stem == "PFADN_synth_only" ? "_2" : "";
    EXPECT_EQ(m->find("mconv1.r1c0.kernel")->data,
              read_h5(path, "1_cb2_conv/1_cb2_conv" + sfx + "/kernel:0")); // cb2 = mask10 = row parity 1
    EXPECT_EQ(m->find("mconv0.r0c1.bias")->data, read_h5(path, "0_cb1_conv/0_cb1_conv" + sfx + "/bias:0"));
    EXPECT_EQ(m->find("ang.head_u.kernel")->data, read_h5(path, e.head_u + "/" + e.head_u + "/kernel:0"));

    // Save and load: the model file carries everything.
    const std::string out = temp_path(e.stem + ".pfadn");
    ASSERT_TRUE(save_model_file(*m, out).ok());
    auto back = load_model_file(out);
    ASSERT_TRUE(back.ok()) << back.message();
    EXPECT_EQ(back->intensity_meaning, e.meaning);
    EXPECT_EQ(back->find("int.map4.kernel")->data, m->find("int.map4.kernel")->data);
  }
}

TEST_F(PfadnAuthorsFiles, ExplicitOptionsOverrideTheMeasurement) {
  KerasImportOptions o;
  o.name = "custom";
  o.intensity_meaning = IntensityMeaning::S0;
  o.aolp_sign = 1;
  o.provenance.camera_serial = "12345";
  o.provenance.date = "2022-11-14";
  auto m = import_keras_h5((models_dir() / "PFADN_mitsuba_weights.h5").string(), o);
  ASSERT_TRUE(m.ok()) << m.message();
  EXPECT_EQ(m->name, "custom");
  EXPECT_EQ(m->intensity_meaning, IntensityMeaning::S0);
  EXPECT_EQ(m->aolp_sign, 1);
  EXPECT_EQ(m->provenance.camera_serial, "12345");
  EXPECT_EQ(m->provenance.date, "2022-11-14");
}

// ---------------------------------------------------------------------------------
// Synthetic Keras files (save_weights layout: root attribute layer_names; per layer a
// group with attribute weight_names and datasets <group>/<weight name>).

class KerasWriter {
public:
  explicit KerasWriter(const std::string &path) : file_(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT)) {}
  ~KerasWriter() {
    write_strings(file_, "layer_names", names_);
    H5Fclose(file_);
  }
  void layer(const std::string &name) { // a layer without weights
    names_.push_back(name);
    const hid_t g = H5Gcreate2(file_, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    write_strings(g, "weight_names", {});
    H5Gclose(g);
  }
  void layer(const std::string &name, const std::string &weight_prefix, const std::vector<int> &kshape,
             const std::vector<float> &kernel, const std::vector<float> &bias) {
    names_.push_back(name);
    const hid_t g = H5Gcreate2(file_, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const std::string k = weight_prefix + "/kernel:0", b = weight_prefix + "/bias:0";
    write_strings(g, "weight_names", {k, b});
    const hid_t sub = H5Gcreate2(g, weight_prefix.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    write_dataset(sub, "kernel:0", kshape, kernel);
    write_dataset(sub, "bias:0", {int(bias.size())}, bias);
    H5Gclose(sub);
    H5Gclose(g);
  }

private:
  static void write_strings(hid_t obj, const char *attr, const std::vector<std::string> &v) {
    std::size_t len = 1;
    for (const auto &s : v)
      len = std::max(len, s.size());
    const hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, len);
    H5Tset_strpad(type, H5T_STR_NULLPAD); // as numpy writes them: no room for a terminator
    const hsize_t n = v.size();
    const hid_t space = H5Screate_simple(1, &n, nullptr);
    const hid_t a = H5Acreate2(obj, attr, type, space, H5P_DEFAULT, H5P_DEFAULT);
    std::vector<char> buf(std::max<std::size_t>(v.size(), 1) * len, '\0');
    for (std::size_t i = 0; i < v.size(); ++i)
      std::memcpy(buf.data() + i * len, v[i].data(), v[i].size());
    H5Awrite(a, type, buf.data());
    H5Aclose(a);
    H5Sclose(space);
    H5Tclose(type);
  }
  static void write_dataset(hid_t g, const char *name, const std::vector<int> &shape, const std::vector<float> &data) {
    std::vector<hsize_t> dims(shape.begin(), shape.end());
    const hid_t space = H5Screate_simple(int(dims.size()), dims.data(), nullptr);
    const hid_t d = H5Dcreate2(g, name, H5T_IEEE_F32LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(d, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data());
    H5Dclose(d);
    H5Sclose(space);
  }
  hid_t file_;
  std::vector<std::string> names_;
};

struct FileRecipe {
  int first_conv_number = 100; // conv2d_100 .. conv2d_110
  int blocks = 2;
  int wrong_shape_layer = -1;  // index into the creation order whose kernel gets a wrong shape
  bool swap_cb_masks = false;  // cb1 is masked as (1,0) and cb2 as (0,1)
};

// Writes `m` as a Keras file, listing the layers in graph order (the branches
// interleaved), as the authors' files do.
void write_keras_file(const std::string &path, const Model &m, const FileRecipe &r) {
  KerasWriter w(path);
  w.layer("input_7");
  for (int b = 0; b < r.blocks; ++b)
    for (int k = 0; k < 4; ++k) {
      int rr = k >> 1, cc = k & 1;
      if (r.swap_cb_masks && (k == 1 || k == 2))
        std::swap(rr, cc);
      const LayerSpec &l = layer(mosaic_conv_layer(std::min(b, 1), rr, cc));
      const std::string name = std::to_string(b) + "_cb" + std::to_string(k);
      w.layer(name + "_crop");
      w.layer(name + "_conv", name + "_conv_7", kernel_shape(l), m.find(kernel_name(l))->data,
              m.find(bias_name(l))->data);
      w.layer(name + "_mask" + std::to_string(rr) + std::to_string(cc));
    }
  static constexpr LayerIndex creation[] = {kIntShrink, kIntMap1,   kIntMap2,  kIntMap3,  kIntMap4, kIntExpand,
                                            kAngReduce, kAngConv1,  kAngConv2, kAngHeadU, kAngHeadV};
  // Graph order interleaves the branches: angle layers first here, to show that the
  // mapping does not depend on it.
  for (int i : {6, 0, 7, 1, 8, 2, 9, 10, 3, 4, 5}) {
    const LayerSpec &l = layer(creation[i]);
    const std::string name = "conv2d_" + std::to_string(r.first_conv_number + i);
    std::vector<int> shape = kernel_shape(l);
    std::vector<float> data = m.find(kernel_name(l))->data;
    if (i == r.wrong_shape_layer) {
      shape[2] += 1;
      data.resize(data.size() / std::size_t(l.in_channels) * std::size_t(l.in_channels + 1), 0.0f);
    }
    w.layer(name, name, shape, data, m.find(bias_name(l))->data);
  }
  const LayerSpec &d = layer(kIntDeconv);
  w.layer("conv2d_transpose_3", "conv2d_transpose_3", kernel_shape(d), m.find(kernel_name(d))->data,
          m.find(bias_name(d))->data);
  w.layer("lambda_3");
}

KerasImportOptions explicit_options() { // random weights have no meaningful flat-field answer
  KerasImportOptions o;
  o.intensity_meaning = IntensityMeaning::S0;
  o.aolp_sign = -1;
  return o;
}

TEST(PfadnKerasImport, MapsLayersByCreationNumberAndMaskName) {
  const Model m = random_model(31);
  const std::string path = temp_path("synthetic.h5");
  write_keras_file(path, m, {});
  KerasImportReport report;
  auto imported = import_keras_h5(path, explicit_options(), &report);
  ASSERT_TRUE(imported.ok()) << imported.message();
  for (const Tensor &t : m.tensors)
    EXPECT_EQ(imported->find(t.name)->data, t.data) << t.name;
  EXPECT_EQ(imported->name, "synthetic");
  EXPECT_EQ(imported->provenance.training_data, "");
  EXPECT_EQ(report.mapping[kAngReduce].rfind("conv2d_106 -> ang.reduce", 0), 0u) << report.mapping[kAngReduce];
}

TEST(PfadnKerasImport, MaskLayerNamesDecideTheParity) {
  const Model m = random_model(32);
  const std::string path = temp_path("swapped.h5");
  FileRecipe r;
  r.swap_cb_masks = true; // cb1 now carries the (1,0) weights, masked 10
  write_keras_file(path, m, r);
  auto imported = import_keras_h5(path, explicit_options());
  ASSERT_TRUE(imported.ok()) << imported.message();
  EXPECT_EQ(imported->find("mconv0.r1c0.kernel")->data, m.find("mconv0.r1c0.kernel")->data);
  EXPECT_EQ(imported->find("mconv1.r0c1.kernel")->data, m.find("mconv1.r0c1.kernel")->data);
}

TEST(PfadnKerasImport, WrongShapeIsNamed) {
  const std::string path = temp_path("wrong_shape.h5");
  FileRecipe r;
  r.wrong_shape_layer = 3; // int.map3
  write_keras_file(path, random_model(33), r);
  auto imported = import_keras_h5(path, explicit_options());
  ASSERT_FALSE(imported.ok());
  EXPECT_NE(imported.message().find("'conv2d_103' (mapped by creation order) maps to 'int.map3' but its kernel has "
                                    "shape [3,3,13,12], expected [3,3,12,12]"),
            std::string::npos)
      << imported.message();
}

TEST(PfadnKerasImport, ThreeBlocksAreRejected) {
  const std::string path = temp_path("three_blocks.h5");
  FileRecipe r;
  r.blocks = 3;
  write_keras_file(path, random_model(34), r);
  auto imported = import_keras_h5(path, explicit_options());
  ASSERT_FALSE(imported.ok());
  EXPECT_NE(imported.message().find("mosaiced-conv block 2"), std::string::npos) << imported.message();
}

TEST(PfadnKerasImport, MissingAndForeignFilesAreRejected) {
  auto missing = import_keras_h5(temp_path("nope.h5"));
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.message().find("does not exist"), std::string::npos);

  const std::string text = temp_path("text.h5");
  std::ofstream(text) << "not hdf5";
  auto foreign = import_keras_h5(text);
  ASSERT_FALSE(foreign.ok());
  EXPECT_NE(foreign.message().find("not an HDF5 file"), std::string::npos);

  const std::string empty = temp_path("empty.h5");
  H5Fclose(H5Fcreate(empty.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT));
  auto no_layers = import_keras_h5(empty);
  ASSERT_FALSE(no_layers.ok());
  EXPECT_NE(no_layers.message().find("layer_names"), std::string::npos);

  const std::string partial = temp_path("partial.h5");
  {
    KerasWriter w(partial);
    w.layer("input_1");
    w.layer("dense", "dense", {4, 4}, std::vector<float>(16, 0.0f), std::vector<float>(4, 0.0f));
  }
  auto wrong = import_keras_h5(partial);
  ASSERT_FALSE(wrong.ok());
  EXPECT_NE(wrong.message().find("'dense'"), std::string::npos) << wrong.message();
}

TEST(PfadnKerasImport, UnclearMeasurementAsksForExplicitOptions) {
  const std::string path = temp_path("random.h5");
  write_keras_file(path, random_model(35), {});
  auto imported = import_keras_h5(path); // random weights: no clear intensity meaning or sign
  ASSERT_FALSE(imported.ok());
  EXPECT_NE(imported.message().find("explicitly"), std::string::npos) << imported.message();
}

} // namespace
