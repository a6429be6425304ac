#pragma once
// polarctl subcommands. Each takes the arguments after its own name and returns the
// process exit status: 0 success, 1 failure of the operation, 2 usage error.
#include <span>
#include <string_view>

namespace polarctl {

using Args = std::span<const std::string_view>;

int demosaic_command(Args args); // offline demosaic of a raw mosaic file
int model_command(Args args);    // model import-keras | info
int status_command(Args args);   // state of a running polard
int snapshot_command(Args args); // the next full frame to files (--trigger: a triggered one, or synchronised)
int trigger_command(Args args);  // fire a software trigger, print the frame it produced
int monitor_command(Args args);  // one status line per second until Ctrl-C
int get_command(Args args);      // read camera features
int set_command(Args args);      // set one camera feature
int record_command(Args args);   // raw mosaics from the stream to an HDF5 recording or a directory
int info_command(Args args);     // summary of an HDF5 recording
int record_on_daemon_command(Args args); // record --on-daemon: polard records itself (dispatched by main)
int reload_command(Args args);   // polard re-reads its config (and authorised keys)
int keygen_command(Args args);   // a CURVE key pair (PREFIX.key, PREFIX.key_secret)

} // namespace polarctl
