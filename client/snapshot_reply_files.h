#pragma once
// The files of one snapshot from polard's SnapshotReply (Reply.snapshot and its plane parts,
// proto/README.md §4): raw.png, the planes' TIFFs, previews and metadata.json, made by
// views/snapshot_files.h (the ones the web view's /snapshot.zip holds). Shared by polarctl
// snapshot, snapshot --trigger and the synchronised capture.
#include <string>
#include <vector>
#include <zmq.hpp>

#include "core/staged_files.h"
#include "core/status.h"
#include "polar/v1/frame.pb.h"
#include "views/encoded_files.h"

namespace polarctl {

// The header's planes read from `planes` (one part per descriptor, each its width x height x
// dtype size) and encoded. The error names the plane that does not fit its descriptor.
polar::Result<polar::views::EncodedFiles> snapshot_reply_files(const polar::v1::FrameHeader &header,
                                                               const std::vector<zmq::message_t> &planes);

// Adds every file to `staged` (nothing appears under its final name before staged.commit()).
polar::Status stage_files(polar::StagedFiles &staged, const polar::views::EncodedFiles &files);

// A snapshot's files written into `dir` (created if missing): staged, and renamed into place only
// when all were written, so a failed run (a full disk, a bad plane) leaves nothing that looks
// like a finished snapshot.
polar::Status write_snapshot_files(const polar::v1::FrameHeader &header, const std::vector<zmq::message_t> &planes,
                                   const std::string &dir);

} // namespace polarctl
