#include "snapshot_reply_files.h"

#include <cstring>
#include <filesystem>
#include <string>

#include "views/snapshot_files.h"

namespace polarctl {

polar::Result<polar::views::EncodedFiles> snapshot_reply_files(const polar::v1::FrameHeader &header,
                                                               const std::vector<zmq::message_t> &planes) {
  if (std::size_t(header.planes_size()) != planes.size())
    return polar::Status::error("snapshot header describes " + std::to_string(header.planes_size()) + " planes but " +
                                std::to_string(planes.size()) + " arrived");
  // The reply's planes as the images of a snapshot (views/snapshot_files.h makes the files).
  polar::views::SnapshotImages images;
  images.header = header;
  for (int i = 0; i < header.planes_size(); ++i) {
    const auto &d = header.planes(i);
    const auto &part = planes[std::size_t(i)];
    const int w = int(d.width()), h = int(d.height());
    const std::size_t bytes_per = d.dtype() == polar::v1::PLANE_DTYPE_F32   ? 4
                                  : d.dtype() == polar::v1::PLANE_DTYPE_U16 ? 2
                                                                            : 1;
    if (part.size() != std::size_t(w) * std::size_t(h) * bytes_per)
      return polar::Status::error("plane " + std::to_string(i) + " has " + std::to_string(part.size()) +
                                  " bytes, its descriptor says " + std::to_string(w) + "x" + std::to_string(h));
    if (d.kind() == polar::v1::PLANE_KIND_RAW && d.dtype() == polar::v1::PLANE_DTYPE_U16) {
      polar::ImageU16 codes(w, h);
      std::memcpy(codes.data(), part.data(), part.size());
      images.raw_codes = std::move(codes);
      continue;
    }
    if (d.kind() == polar::v1::PLANE_KIND_VALIDITY && d.dtype() == polar::v1::PLANE_DTYPE_U8) {
      images.planes.validity.resize(w, h);
      std::memcpy(images.planes.validity.data(), part.data(), part.size());
      continue;
    }
    if (d.dtype() != polar::v1::PLANE_DTYPE_F32)
      continue;
    polar::ImageF *plane = nullptr;
    switch (d.kind()) {
    case polar::v1::PLANE_KIND_INTENSITY: plane = &images.planes.s0; break;
    case polar::v1::PLANE_KIND_AOLP: plane = &images.planes.aolp; break;
    case polar::v1::PLANE_KIND_DOLP: plane = &images.planes.dolp; break;
    case polar::v1::PLANE_KIND_S1: plane = &images.planes.s1; break;
    case polar::v1::PLANE_KIND_S2: plane = &images.planes.s2; break;
    case polar::v1::PLANE_KIND_AOLP_SIGMA: plane = &images.planes.aolp_sigma; break;
    default: break;
    }
    if (!plane)
      continue;
    plane->resize(w, h);
    std::memcpy(plane->data(), part.data(), part.size());
  }
  auto files = polar::views::snapshot_files(images);
  if (!files.ok())
    return polar::Status::error("snapshot: " + files.message());
  return std::move(*files);
}

polar::Status stage_files(polar::StagedFiles &staged, const polar::views::EncodedFiles &files) {
  for (const auto &[name, bytes] : files)
    if (auto s = staged.add(name, bytes); !s.ok())
      return s;
  return polar::Status();
}

polar::Status write_snapshot_files(const polar::v1::FrameHeader &header, const std::vector<zmq::message_t> &planes,
                                   const std::string &dir) {
  auto files = snapshot_reply_files(header, planes);
  if (!files.ok())
    return files.status();
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec)
    return polar::Status::error("cannot create '" + dir + "': " + ec.message());
  polar::StagedFiles staged(dir);
  if (auto s = stage_files(staged, *files); !s.ok())
    return s;
  return staged.commit();
}

} // namespace polarctl
