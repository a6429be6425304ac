#include "demosaic/pfadn/engine.h"

#include <algorithm>
#include <string>

#include "demosaic/demosaicer.h"

namespace polar::pfadn {

struct Engine::Frame {
  const ImageF *network_input = nullptr; // the mosaic, or `padded` for another phase
  ImageF padded;
  std::vector<std::array<Span, 2>> tiles;
  TileOutputs outputs;
};

namespace {

// The reflect-101 one-pixel pad that brings a frame into the model's phase (engine.h).
void pad_to_phase(const ImageF &in, bool pad_x, bool pad_y, ImageF &out) {
  const int w = in.width(), h = in.height();
  const int ox = pad_x ? 1 : 0, oy = pad_y ? 1 : 0;
  out.resize(w + 2 * ox, h + 2 * oy);
  auto source_row = [&](int y) { return y < 0 ? 1 : y >= h ? h - 2 : y; };
  for (int y = -oy; y < h + oy; ++y) {
    const float *src = in.row(source_row(y));
    float *dst = out.row(y + oy);
    std::copy(src, src + w, dst + ox);
    if (pad_x) {
      dst[0] = src[1];
      dst[w + 1] = src[w - 2];
    }
  }
}

Status check_options(const EngineOptions &o) {
  for (auto [name, v] : {std::pair{"tile width", o.tile_width}, std::pair{"tile height", o.tile_height}})
    if (v < 8 || v % 2 != 0 || v > 8192)
      return Status::error(std::string("PFADN ") + name + " " + std::to_string(v) +
                           " is invalid: expected an even number of pixels in [8, 8192]");
  if (!o.kernels.pfadn_layers || !o.kernels.polar_math)
    return Status::error(std::string("PFADN engine options: no kernels (the ") +
                         (o.kernels.pfadn_layers ? "polar_math" : "pfadn_layers") +
                         " table is null): pass kernels::select_kernel_set() or another kernel set");
  if (o.threads < 0 || o.threads > 1024)
    return Status::error("PFADN threads " + std::to_string(o.threads) + " is invalid: expected 0 (one per core) to 1024");
  return {};
}

} // namespace

Engine::Engine(Model model, EngineOptions options) : model_(std::move(model)), options_(std::move(options)) {}
// Tiles of this engine's frames use its scratch and weights: let them finish first.
Engine::~Engine() {
  if (pool_)
    pool_->wait_idle();
}

Result<std::unique_ptr<Engine>> Engine::create(Model model, EngineOptions options) {
  if (Status s = model.validate(); !s)
    return Status::error("model '" + model.name + "': " + s.message());
  if (Status s = check_options(options); !s)
    return s;
  std::unique_ptr<Engine> e(new Engine(std::move(model), std::move(options)));
  e->weights_ = std::make_unique<PreparedWeights>(e->model_);
  e->pool_ = e->options_.pool ? e->options_.pool : std::make_shared<ThreadPool>(e->options_.threads);
  // The largest tile's plan is that of a full-size tile well inside a large image:
  // clipping at a border only shrinks windows.
  const int margin = 64;
  const Span x{2 * margin, 2 * margin + e->options_.tile_width};
  const Span y{2 * margin, 2 * margin + e->options_.tile_height};
  const TilePlan largest{plan_axis(x, x.end + 2 * margin), plan_axis(y, y.end + 2 * margin)};
  e->scratch_.resize(std::size_t(e->pool_->size()));
  for (TileScratch &s : e->scratch_)
    s.reserve(largest);
  return e;
}

std::size_t Engine::scratch_bytes_per_worker() const { return scratch_.empty() ? 0 : scratch_.front().bytes(); }

Result<std::shared_ptr<Engine::Frame>> Engine::prepare(const ImageF &mosaic, MosaicPhase phase, PolarPlanes &out,
                                                       RawOutputs *raw) {
  if (Status s = check_mosaic_size(mosaic); !s)
    return s;
  if (mosaic.width() < 4 || mosaic.height() < 4)
    return Status::error("mosaic is " + std::to_string(mosaic.width()) + "x" + std::to_string(mosaic.height()) +
                         ": PFADN needs at least 4x4 pixels");
  if (phase.dx > 1 || phase.dy > 1)
    return Status::error("mosaic phase must have dx, dy in {0,1}");
  auto frame = std::make_shared<Frame>();
  const bool pad_x = (phase.dx ^ model_.mosaic_layout.dx) != 0;
  const bool pad_y = (phase.dy ^ model_.mosaic_layout.dy) != 0;
  if (pad_x || pad_y) {
    pad_to_phase(mosaic, pad_x, pad_y, frame->padded);
    frame->network_input = &frame->padded;
  } else {
    frame->network_input = &mosaic;
  }
  const ImageF &in = *frame->network_input;
  frame->tiles = make_tile_grid(in.width(), in.height(), options_.tile_width, options_.tile_height);

  const int w = mosaic.width(), h = mosaic.height();
  out.resize(w, h);
  TileOutputs &o = frame->outputs;
  o.width = w;
  o.height = h;
  o.offset_x = pad_x ? 1 : 0;
  o.offset_y = pad_y ? 1 : 0;
  o.s0 = out.s0.data();
  o.s1 = out.s1.data();
  o.s2 = out.s2.data();
  o.aolp = out.aolp.data();
  o.dolp = out.dolp.data();
  if (raw) {
    raw->intensity.resize(w, h);
    raw->u.resize(w, h);
    raw->v.resize(w, h);
    o.raw_intensity = raw->intensity.data();
    o.raw_u = raw->u.data();
    o.raw_v = raw->v.data();
  }
  return frame;
}

void Engine::run_tile_of(Frame &frame, int worker, std::size_t index) {
  const TileContext context{&model_, weights_.get(), options_.kernels.pfadn_layers, options_.kernels.polar_math};
  pfadn::run_tile(context, *frame.network_input, frame.tiles[index], scratch_[std::size_t(worker)], frame.outputs);
}

Status Engine::submit(const ImageF &mosaic, MosaicPhase phase, PolarPlanes &out, RawOutputs *raw,
                      std::function<void()> done) {
  auto frame = prepare(mosaic, phase, out, raw);
  if (!frame)
    return frame.status();
  std::shared_ptr<Frame> f = std::move(*frame);
  const std::size_t count = f->tiles.size();
  Frame *fp = f.get();
  pool_->submit(
      count, [this, fp](int worker, std::size_t index) { run_tile_of(*fp, worker, index); },
      [f = std::move(f), done = std::move(done)]() mutable {
        f.reset(); // the frame's padded copy is not needed by the callback
        if (done)
          done();
      });
  return {};
}

Status Engine::run(const ImageF &mosaic, MosaicPhase phase, PolarPlanes &out, RawOutputs *raw) {
  auto frame = prepare(mosaic, phase, out, raw);
  if (!frame)
    return frame.status();
  Frame &f = **frame;
  pool_->run(f.tiles.size(), [this, &f](int worker, std::size_t index) { run_tile_of(f, worker, index); });
  return {};
}

} // namespace polar::pfadn
