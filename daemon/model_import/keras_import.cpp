#include "model_import/keras_import.h"

#include <hdf5.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <map>
#include <string_view>

#include "demosaic/pfadn/engine.h"
#include "demosaic/pfadn/network.h"
#include "kernels/kernel_set.h"
#include "kernels/reference/pfadn_layers.h"

namespace polar::pfadn {

namespace {

// ---------------------------------------------------------------------------------
// Minimal RAII over the HDF5 C API.

class Handle {
public:
  using Closer = herr_t (*)(hid_t);
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  ~Handle() {
    if (id_ >= 0)
      closer_(id_);
  }
  Handle(const Handle &) = delete;
  Handle &operator=(const Handle &) = delete;
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

private:
  hid_t id_;
  Closer closer_;
};

// HDF5 prints its error stack to stderr by default; we report our own messages instead.
class QuietHdf5Errors {
public:
  QuietHdf5Errors() {
    H5Eget_auto2(H5E_DEFAULT, &old_func_, &old_data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietHdf5Errors() { H5Eset_auto2(H5E_DEFAULT, old_func_, old_data_); }

private:
  H5E_auto2_t old_func_ = nullptr;
  void *old_data_ = nullptr;
};

bool has_attribute(hid_t object, const char *name) { return H5Aexists(object, name) > 0; }
bool has_link(hid_t group, const std::string &name) { return H5Lexists(group, name.c_str(), H5P_DEFAULT) > 0; }

// A string or string-array attribute (fixed-length or variable-length strings). An
// attribute of another type (Keras writes an empty float array for "no weights")
// yields an empty list.
Result<std::vector<std::string>> read_string_attribute(hid_t object, const char *name, const std::string &where) {
  Handle attr(H5Aopen(object, name, H5P_DEFAULT), H5Aclose);
  if (!attr.ok())
    return Status::error(where + ": attribute '" + name + "' cannot be opened");
  Handle type(H5Aget_type(attr.get()), H5Tclose);
  Handle space(H5Aget_space(attr.get()), H5Sclose);
  if (!type.ok() || !space.ok())
    return Status::error(where + ": attribute '" + name + "' has no readable type");
  std::vector<std::string> out;
  if (H5Tget_class(type.get()) != H5T_STRING)
    return out;
  const hssize_t count = H5Sget_simple_extent_npoints(space.get());
  if (count < 0)
    return Status::error(where + ": attribute '" + name + "' has an unreadable extent");
  if (count == 0)
    return out;
  if (H5Tis_variable_str(type.get()) > 0) {
    Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mem.get(), H5T_VARIABLE);
    std::vector<char *> ptrs(std::size_t(count), nullptr);
    if (H5Aread(attr.get(), mem.get(), ptrs.data()) < 0)
      return Status::error(where + ": attribute '" + name + "' cannot be read");
    for (char *p : ptrs)
      out.emplace_back(p ? p : "");
#if H5_VERSION_GE(1, 12, 0)
    H5Treclaim(mem.get(), space.get(), H5P_DEFAULT, ptrs.data());
#else
    H5Dvlen_reclaim(mem.get(), space.get(), H5P_DEFAULT, ptrs.data());
#endif
    return out;
  }
  const std::size_t size = H5Tget_size(type.get());
  if (size == 0 || size > 4096)
    return Status::error(where + ": attribute '" + name + "' has an unsupported string size");
  // Read with the file's own string type: numpy writes NULLPAD strings that fill the
  // whole size, which a NULLTERM memory type would cut by one character.
  Handle mem(H5Tcopy(type.get()), H5Tclose);
  std::vector<char> buffer(std::size_t(count) * size);
  if (H5Aread(attr.get(), mem.get(), buffer.data()) < 0)
    return Status::error(where + ": attribute '" + name + "' cannot be read");
  for (hssize_t i = 0; i < count; ++i) {
    std::string s(buffer.data() + std::size_t(i) * size, size);
    s.erase(std::find(s.begin(), s.end(), '\0'), s.end());
    while (!s.empty() && s.back() == ' ')
      s.pop_back();
    out.push_back(std::move(s));
  }
  return out;
}

struct KerasWeight {
  std::vector<int> shape;
  std::vector<float> data;
};

Result<KerasWeight> read_dataset(hid_t group, const std::string &path, const std::string &where) {
  Handle ds(H5Dopen2(group, path.c_str(), H5P_DEFAULT), H5Dclose);
  if (!ds.ok())
    return Status::error(where + ": dataset '" + path + "' is missing");
  Handle type(H5Dget_type(ds.get()), H5Tclose);
  if (H5Tget_class(type.get()) != H5T_FLOAT)
    return Status::error(where + ": dataset '" + path + "' is not floating point");
  Handle space(H5Dget_space(ds.get()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 1 || rank > 8)
    return Status::error(where + ": dataset '" + path + "' has unsupported rank " + std::to_string(rank));
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank), 0);
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  KerasWeight w;
  std::size_t n = 1;
  for (hsize_t d : dims) {
    if (d == 0 || d > (1u << 20))
      return Status::error(where + ": dataset '" + path + "' has an invalid dimension");
    w.shape.push_back(int(d));
    n *= std::size_t(d);
  }
  if (n > (16u << 20))
    return Status::error(where + ": dataset '" + path + "' is too large for a PFADN layer");
  w.data.resize(n);
  if (H5Dread(ds.get(), H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, w.data.data()) < 0)
    return Status::error(where + ": dataset '" + path + "' cannot be read");
  return w;
}

struct KerasLayer {
  std::string name;
  std::optional<KerasWeight> kernel;
  std::optional<KerasWeight> bias;
};

std::string shape_text(const std::vector<int> &shape) {
  std::string s = "[";
  for (std::size_t i = 0; i < shape.size(); ++i)
    s += (i ? "," : "") + std::to_string(shape[i]);
  return s + "]";
}

std::string today_iso() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[16];
  std::strftime(buf, sizeof buf, "%Y-%m-%d", &tm);
  return buf;
}

// What the authors' README says each of their published files was trained on.
std::string known_training_data(const std::string &stem) {
  if (stem == "PFADN_synth_only")
    return "synthetic data only (PFADN authors)";
  if (stem == "PFADN_mitsuba_weights")
    return "scenes rendered with the Mitsuba 2 polarization renderer (PFADN authors)";
  if (stem == "PFADN_camera_model_14_11")
    return "real data from a FLIR Blackfly (Sony IMX250MZR) acquired with the LCD method (PFADN authors)";
  return "";
}

// Tiny parsers for Keras layer names (std::regex is heavy and trips GCC 12 warnings).
bool eat(std::string_view &s, std::string_view prefix) {
  if (!s.starts_with(prefix))
    return false;
  s.remove_prefix(prefix.size());
  return true;
}
bool eat_number(std::string_view &s, int &value) {
  std::size_t n = 0;
  value = 0;
  while (n < s.size() && n < 6 && s[n] >= '0' && s[n] <= '9')
    value = value * 10 + (s[n++] - '0');
  s.remove_prefix(n);
  return n > 0;
}
// "<b>_cb<k>_conv" -> (b, k)
bool parse_mosaic_conv(std::string_view s, int &block, int &k) {
  return eat_number(s, block) && eat(s, "_cb") && eat_number(s, k) && eat(s, "_conv") && s.empty();
}
// "<b>_cb<k>_mask<r><c>" -> (b, k, r, c)
bool parse_mask(std::string_view s, int &block, int &k, int &r, int &c) {
  if (!(eat_number(s, block) && eat(s, "_cb") && eat_number(s, k) && eat(s, "_mask") && s.size() == 2))
    return false;
  r = s[0] - '0';
  c = s[1] - '0';
  return (r == 0 || r == 1) && (c == 0 || c == 1);
}
// Keras auto-names: "<base>" is number 0, "<base>_<N>" is number N.
bool parse_auto_name(std::string_view s, std::string_view base, int &number) {
  if (!eat(s, base))
    return false;
  number = 0;
  if (s.empty())
    return true;
  return eat(s, "_") && eat_number(s, number) && s.empty();
}

} // namespace

Result<FlatFieldMeasurement> measure_flat_fields(const Model &model) {
  Model probe = model;
  probe.intensity_meaning = IntensityMeaning::S0;
  probe.input_scale = 1.0f;
  EngineOptions options;
  options.threads = 1;
  options.kernels = kernels::select_kernel_set();
  options.kernels.pfadn_layers = &kernels::pfadn_layers_reference();
  options.tile_width = options.tile_height = 64;
  auto engine = Engine::create(std::move(probe), options);
  if (!engine)
    return engine.status();
  constexpr int size = 48, lo = 20, hi = 28; // the centre is out of reach of the borders
  const double pi = std::acos(-1.0);
  auto run = [&](double s0, double dolp, double aolp, RawOutputs &raw) -> Status {
    ImageF mosaic(size, size);
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x) {
        const double theta = filter_angle_radians(model.mosaic_layout.filter_at(x, y));
        mosaic.at(x, y) = float(0.5 * s0 * (1.0 + dolp * std::cos(2.0 * (aolp - theta))));
      }
    PolarPlanes planes;
    return (*engine)->run(mosaic, model.mosaic_layout, planes, &raw);
  };
  FlatFieldMeasurement m;
  int n = 0;
  for (double level : {0.1, 0.25, 0.4}) {
    RawOutputs raw;
    if (Status s = run(2.0 * level, 0.0, 0.0, raw); !s)
      return s;
    for (int y = lo; y < hi; ++y)
      for (int x = lo; x < hi; ++x, ++n)
        m.intensity_ratio += raw.intensity.at(x, y) / (2.0 * level);
  }
  m.intensity_ratio /= n;
  n = 0;
  for (double deg : {-60.0, -20.0, 25.0, 70.0}) {
    RawOutputs raw;
    const double truth = deg * pi / 180.0;
    if (Status s = run(0.8, 0.6, truth, raw); !s)
      return s;
    for (int y = lo; y < hi; ++y)
      for (int x = lo; x < hi; ++x, ++n) {
        const double half = 0.5 * std::atan2(raw.v.at(x, y), raw.u.at(x, y));
        auto err = [&](double estimate) { // difference modulo pi, in degrees
          double d = std::fmod(std::abs(estimate - truth), pi);
          return std::min(d, pi - d) * 180.0 / pi;
        };
        m.aolp_error_deg_minus += err(-half);
        m.aolp_error_deg_plus += err(half);
      }
  }
  m.aolp_error_deg_minus /= n;
  m.aolp_error_deg_plus /= n;
  return m;
}

Result<Model> import_keras_h5(const std::string &path, const KerasImportOptions &options, KerasImportReport *report) {
  KerasImportReport local_report;
  KerasImportReport &rep = report ? *report : local_report;
  const std::string where = "Keras file '" + path + "'";
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    return Status::error(where + " does not exist or is not a file");

  QuietHdf5Errors quiet;
  if (H5Fis_hdf5(path.c_str()) <= 0)
    return Status::error(where + " is not an HDF5 file");
  Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.ok())
    return Status::error(where + " cannot be opened by HDF5");
  // model.save() puts the weights in a "model_weights" group; save_weights() at the root.
  const bool full_model = has_link(file.get(), "model_weights");
  Handle root(H5Gopen2(file.get(), full_model ? "model_weights" : "/", H5P_DEFAULT), H5Gclose);
  if (!root.ok() || !has_attribute(root.get(), "layer_names"))
    return Status::error(where + " has no Keras 'layer_names' attribute: not a Keras weights file");
  auto layer_names = read_string_attribute(root.get(), "layer_names", where);
  if (!layer_names)
    return layer_names.status();

  std::string keras_version = "unknown", backend = "unknown";
  for (hid_t obj : {file.get(), root.get()}) {
    if (has_attribute(obj, "keras_version"))
      if (auto v = read_string_attribute(obj, "keras_version", where); v && !v->empty())
        keras_version = v->front();
    if (has_attribute(obj, "backend"))
      if (auto v = read_string_attribute(obj, "backend", where); v && !v->empty())
        backend = v->front();
  }

  // Every layer with weights, with its kernel and bias.
  std::vector<KerasLayer> weighted;
  for (const std::string &name : *layer_names) {
    const std::string lw = where + ", layer '" + name + "'";
    Handle group(H5Gopen2(root.get(), name.c_str(), H5P_DEFAULT), H5Gclose);
    if (!group.ok())
      return Status::error(lw + " is listed in layer_names but has no group");
    if (!has_attribute(group.get(), "weight_names"))
      continue;
    auto weight_names = read_string_attribute(group.get(), "weight_names", lw);
    if (!weight_names)
      return weight_names.status();
    if (weight_names->empty())
      continue;
    KerasLayer layer{name, {}, {}};
    for (const std::string &wn : *weight_names) {
      auto w = read_dataset(group.get(), wn, lw);
      if (!w)
        return w.status();
      const bool is_kernel = wn.find("kernel") != std::string::npos;
      const bool is_bias = wn.find("bias") != std::string::npos;
      auto &slot = is_kernel ? layer.kernel : layer.bias;
      if ((!is_kernel && !is_bias) || slot)
        return Status::error(lw + " has an unexpected weight '" + wn + "' (expected one kernel and one bias)");
      slot = std::move(*w);
    }
    if (!layer.kernel || !layer.bias)
      return Status::error(lw + " lacks its " + std::string(layer.kernel ? "bias" : "kernel"));
    weighted.push_back(std::move(layer));
  }

  // Mosaiced-conv parities from the mask layers, e.g. "0_cb1_mask01" -> (0, 1).
  std::map<std::pair<int, int>, std::pair<int, int>> mask_parity;
  for (const std::string &name : *layer_names) {
    int block = 0, k = 0, r = 0, c = 0;
    if (parse_mask(name, block, k, r, c))
      mask_parity[{block, k}] = {r, c};
  }

  std::array<const KerasLayer *, kLayerCount> assigned{};
  std::vector<std::pair<int, const KerasLayer *>> convs;
  std::vector<std::pair<int, const KerasLayer *>> deconvs;
  for (const KerasLayer &l : weighted) {
    int block = 0, k = 0, number = 0;
    if (parse_mosaic_conv(l.name, block, k)) {
      if (block >= kMosaicConvBlocks)
        return Status::error(where + " has mosaiced-conv block " + std::to_string(block) + " (layer '" + l.name +
                             "'); architecture '" + std::string(kArchitectureId) + "' version " +
                             std::to_string(kArchitectureVersion) + " has " + std::to_string(kMosaicConvBlocks));
      if (k > 3)
        return Status::error(where + ": layer '" + l.name + "' is not one of the four convs cb0..cb3 of a block");
      int r = k >> 1, c = k & 1; // the paper's mask M_{2r+c}
      if (auto it = mask_parity.find({block, k}); it != mask_parity.end()) {
        r = it->second.first;
        c = it->second.second;
      }
      const LayerIndex index = mosaic_conv_layer(block, r, c);
      if (assigned[index])
        return Status::error(where + ": layers '" + assigned[index]->name + "' and '" + l.name +
                             "' both serve parity (" + std::to_string(r) + "," + std::to_string(c) + ") of block " +
                             std::to_string(block));
      assigned[index] = &l;
    } else if (parse_auto_name(l.name, "conv2d_transpose", number)) {
      deconvs.push_back({number, &l});
    } else if (parse_auto_name(l.name, "conv2d", number)) {
      convs.push_back({number, &l});
    } else {
      return Status::error(where + " has a layer with weights that PFADN does not have: '" + l.name + "'");
    }
  }
  static constexpr LayerIndex creation_order[] = {kIntShrink, kIntMap1,   kIntMap2,  kIntMap3,
                                                  kIntMap4,   kIntExpand, kAngReduce, kAngConv1,
                                                  kAngConv2,  kAngHeadU,  kAngHeadV};
  constexpr std::size_t conv_count = std::size(creation_order);
  if (convs.size() != conv_count)
    return Status::error(where + " has " + std::to_string(convs.size()) + " conv2d layers with weights; PFADN has " +
                         std::to_string(conv_count));
  if (deconvs.size() != 1)
    return Status::error(where + " has " + std::to_string(deconvs.size()) +
                         " conv2d_transpose layers with weights; PFADN has 1");
  std::sort(convs.begin(), convs.end(), [](const auto &a, const auto &b) { return a.first < b.first; });
  for (std::size_t i = 1; i < convs.size(); ++i)
    if (convs[i].first == convs[i - 1].first)
      return Status::error(where + ": layers '" + convs[i - 1].second->name + "' and '" + convs[i].second->name +
                           "' have the same creation number");
  for (std::size_t i = 0; i < conv_count; ++i)
    assigned[creation_order[i]] = convs[i].second;
  assigned[kIntDeconv] = deconvs.front().second;

  Model model;
  const std::string stem = std::filesystem::path(path).stem().string();
  model.name = options.name.empty() ? stem : options.name;
  model.architecture = std::string(kArchitectureId);
  model.architecture_version = kArchitectureVersion;
  model.input_scale = options.input_scale;
  model.mosaic_layout = options.mosaic_layout;
  for (int i = 0; i < kLayerCount; ++i) {
    const LayerSpec &spec = layers()[std::size_t(i)];
    const KerasLayer *l = assigned[std::size_t(i)];
    if (!l)
      return Status::error(where + " has no layer for '" + std::string(spec.name) + "' (" + std::string(spec.role) +
                           ")");
    const std::string how = spec.kind == LayerKind::Conv2d ? " (mapped by creation order)" : "";
    if (l->kernel->shape != kernel_shape(spec))
      return Status::error(where + ": layer '" + l->name + "'" + how + " maps to '" + std::string(spec.name) +
                           "' but its kernel has shape " + shape_text(l->kernel->shape) + ", expected " +
                           shape_text(kernel_shape(spec)));
    if (l->bias->shape != std::vector<int>{spec.out_channels})
      return Status::error(where + ": layer '" + l->name + "'" + how + " maps to '" + std::string(spec.name) +
                           "' but its bias has shape " + shape_text(l->bias->shape) + ", expected [" +
                           std::to_string(spec.out_channels) + "]");
    model.tensors.push_back({kernel_name(spec), l->kernel->shape, l->kernel->data});
    model.tensors.push_back({bias_name(spec), l->bias->shape, l->bias->data});
    rep.mapping.push_back(l->name + " -> " + std::string(spec.name) + " " + shape_text(l->kernel->shape) + "  (" +
                          std::string(spec.role) + ")");
  }

  Provenance &p = model.provenance;
  p = options.provenance;
  if (p.source.empty())
    p.source = "Keras HDF5 weights '" + std::filesystem::path(path).filename().string() + "' (keras " +
               keras_version + ", backend " + backend + ")";
  if (p.training_data.empty())
    p.training_data = known_training_data(stem);
  if (p.date.empty())
    p.date = today_iso();
  if (p.tool.empty())
    p.tool = std::string("polarctl model import-keras ") + POLAR_VERSION;

  // Settle intensity meaning and AoLP sign (given, or measured).
  model.intensity_meaning = options.intensity_meaning.value_or(IntensityMeaning::S0);
  model.aolp_sign = options.aolp_sign.value_or(-1);
  if (Status s = model.validate(); !s)
    return Status::error(where + ": " + s.message());
  auto measured = measure_flat_fields(model);
  if (!measured)
    return Status::error(where + ": flat-field check failed: " + measured.message());
  rep.intensity_ratio = measured->intensity_ratio;
  rep.aolp_error_deg_minus = measured->aolp_error_deg_minus;
  rep.aolp_error_deg_plus = measured->aolp_error_deg_plus;
  char line[256];
  std::snprintf(line, sizeof line, "flat fields: raw intensity / S0 = %.3f; AoLP error %.2f deg with sign -1, %.2f deg with sign +1",
                rep.intensity_ratio, rep.aolp_error_deg_minus, rep.aolp_error_deg_plus);
  rep.notes.push_back(line);
  if (!options.intensity_meaning) {
    const double r = rep.intensity_ratio;
    if (r > 0.3 && r <= 0.65)
      model.intensity_meaning = IntensityMeaning::HalfS0;
    else if (r >= 0.75 && r < 1.6)
      model.intensity_meaning = IntensityMeaning::S0;
    else
      return Status::error(where + ": cannot tell whether the intensity output means S0 or S0/2 (flat fields give " +
                           std::to_string(r) + " x S0); pass the intensity meaning explicitly (s0 or half_s0)");
    rep.notes.push_back(std::string("intensity meaning measured: ") +
                        std::string(intensity_meaning_name(model.intensity_meaning)));
  }
  if (!options.aolp_sign) {
    const double minus = rep.aolp_error_deg_minus, plus = rep.aolp_error_deg_plus;
    if (minus < 10.0 && plus > 30.0)
      model.aolp_sign = -1;
    else if (plus < 10.0 && minus > 30.0)
      model.aolp_sign = 1;
    else
      return Status::error(where + ": cannot tell the AoLP sign from polarised flat fields (mean error " +
                           std::to_string(minus) + " deg with -1, " + std::to_string(plus) +
                           " deg with +1); pass the AoLP sign explicitly");
    rep.notes.push_back("AoLP sign measured: " + std::to_string(model.aolp_sign));
  }
  return model;
}

} // namespace polar::pfadn
