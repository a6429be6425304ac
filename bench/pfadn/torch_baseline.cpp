#include "torch_baseline.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

#include "demosaic/pfadn/model_file.h"
#include "demosaic/pfadn/network.h"

namespace pfadn_bench {

using namespace polar;
using namespace polar::pfadn;

namespace {


std::string find_torch_script(const Options &o) {
  if (!o.torch_script.empty())
    return o.torch_script;
  std::vector<std::filesystem::path> candidates{"bench/pfadn_torch.py"};
  char exe[4096];
  const ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
  if (n > 0) {
    exe[n] = 0;
    const auto dir = std::filesystem::path(exe).parent_path();
    candidates.push_back(dir / ".." / ".." / "bench" / "pfadn_torch.py");
    candidates.push_back(dir / ".." / "bench" / "pfadn_torch.py");
  }
  for (const auto &c : candidates)
    if (std::filesystem::exists(c))
      return std::filesystem::weakly_canonical(c).string();
  return {};
}

void write_floats(std::ofstream &f, const float *p, std::size_t n) {
  f.write(reinterpret_cast<const char *>(p), std::streamsize(n * sizeof(float)));
}

} // namespace

void run_torch(const Options &o, const Model &model, const ImageF &mosaic, const RawOutputs &ours,
               const std::vector<std::pair<int, EngineTiming>> &our_ms) {
  std::printf("\nPyTorch on the same frame:\n");
  if (std::system("/usr/bin/python3 -c 'import torch' >/dev/null 2>&1") != 0) {
    std::printf("  skipped: /usr/bin/python3 cannot import torch (apt-get install python3-torch)\n");
    return;
  }
  const std::string script = find_torch_script(o);
  if (script.empty()) {
    std::printf("  skipped: bench/pfadn_torch.py not found (run from the repository root or pass --torch-script)\n");
    return;
  }
  char dir_template[] = "/tmp/polar-pfadn-bench-XXXXXX";
  if (!mkdtemp(dir_template)) {
    std::printf("  skipped: cannot create a temporary folder\n");
    return;
  }
  const std::filesystem::path dir = dir_template;
  if (Status s = save_model_file(model, (dir / "model.pfadn").string()); !s) {
    std::printf("  skipped: cannot write the model file: %s\n", s.message().c_str());
    std::filesystem::remove_all(dir);
    return;
  }
  {
    std::ofstream m(dir / "mosaic.bin", std::ios::binary);
    for (int y = 0; y < mosaic.height(); ++y)
      write_floats(m, mosaic.row(y), std::size_t(mosaic.width()));
  }
  const int w = mosaic.width(), h = mosaic.height();
  for (int threads : o.threads) {
    const std::string cmd = "/usr/bin/python3 '" + script + "' --dir '" + dir.string() + "' --width " +
                            std::to_string(w) + " --height " + std::to_string(h) + " --threads " +
                            std::to_string(threads) + " --runs " + std::to_string(o.torch_runs);
    FILE *p = popen(cmd.c_str(), "r");
    double ms = 0, cpu = 0;
    char line[512];
    while (p && std::fgets(line, sizeof line, p))
      if (std::sscanf(line, "ms_per_frame=%lf", &ms) != 1 && std::sscanf(line, "cpu_ms_per_frame=%lf", &cpu) != 1)
        std::printf("  [torch] %s", line);
    const int rc = p ? pclose(p) : -1;
    if (rc != 0 || ms <= 0) {
      std::printf("  %d thread%s: the script failed (exit %d)\n", threads, threads > 1 ? "s" : " ", rc);
      continue;
    }
    const EngineTiming *ours = timing_for(our_ms, threads);
    std::printf("  %d thread%s: %9.1f ms/frame  %6.1f GFLOP/s  CPU %9.1f ms/frame", threads, threads > 1 ? "s" : " ",
                ms, macs_per_pixel() * 2.0 * w * h / (ms * 1e6), cpu);
    if (ours)
      std::printf("  -> PFADN engine is %.1fx faster (%.1fx in CPU time)", ms / ours->median_ms, cpu / ours->cpu_ms);
    std::printf("\n");
  }
  auto read = [&](const char *name) {
    std::vector<float> v(std::size_t(w) * h, NAN);
    std::ifstream f(dir / name, std::ios::binary);
    f.read(reinterpret_cast<char *>(v.data()), std::streamsize(v.size() * sizeof(float)));
    return v;
  };
  const int margin = 32;
  const Agreement ai = compare_interior(ours.intensity, read("intensity.bin"), margin);
  const Agreement au = compare_interior(ours.u, read("u.bin"), margin);
  const Agreement av = compare_interior(ours.v, read("v.bin"), margin);
  std::printf("  agreement with the engine %d px inside the border: intensity max |d| = %.2e (of max %.3f), "
              "u %.2e, v %.2e\n",
              margin, ai.max_abs, ai.scale, au.max_abs, av.max_abs);
  std::filesystem::remove_all(dir);
}

} // namespace pfadn_bench
