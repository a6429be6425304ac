#pragma once
// A directory of raw mosaic image files as a batch source (client/batch_source.h).
#include <memory>
#include <string>

#include "batch_source.h"

namespace polarctl {

// polarctl record's recorded-frame layout (DIR/frameNNNNNN/mosaic.png with meta.json: bits,
// phase and the FrameHeader of each frame) when DIR has such entries, else every *.png,
// *.tif, *.tiff in DIR in name order (options.bits and options.phase for all of them). Every
// file's header is checked at open (size against options.limits; all the same size and bit
// depth), so a bad file is named before any frame is computed.
polar::Result<std::unique_ptr<BatchSource>> open_image_dir_source(const std::string &dir,
                                                                  const BatchSourceOptions &options);

} // namespace polarctl
