#pragma once
// The command line of polar-pfadn-bench (usage in main.cpp).
#include <string>
#include <vector>

namespace pfadn_bench {

struct Options {
  std::string model_path;
  int runs = 5;
  int baseline_runs = 3; // OpenCV DNN takes seconds per frame
  int torch_runs = 1;    // PyTorch tens of seconds
  int width = 2448;
  int height = 2048;
  int tile = 320;        // tile width (and height unless --tile WxH); the engine's default
  int tile_height = 320;
  std::vector<int> threads{1, 2};
  std::vector<std::string> tiers; // empty: every compiled tier this CPU supports
  bool reference = false;
  bool opencv = true;
  bool torch = true;
  std::string torch_script;
};

// Exits with the usage text on a bad command line.
Options parse(int argc, char **argv);

} // namespace pfadn_bench
