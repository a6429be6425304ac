#pragma once
// The folder of one camera in a synchronised capture (polarctl snapshot --trigger with several
// daemons): DIR/<serial>/. The serial comes from a reply header, i.e. from the camera (GenICam
// DeviceSerialNumber, printable ASCII) through a daemon: polard only runs cameras whose serial
// passes config/daemon_config.h valid_serial() (letters, digits, '-', '_', '.', not starting
// with '.', at most 64), but polarctl may talk to another build or a hostile peer, so the name is
// made safe here whatever the text: it can never leave DIR.
#include <string>
#include <string_view>
#include <vector>

namespace polarctl {

// `serial` with every character but ASCII letters, digits, '-', '_' and '.' replaced by '_', a
// leading '.' replaced by '_' (so never ".", ".." or hidden), cut to 64 characters; "camera"
// when empty. A valid polard serial is returned unchanged.
std::string camera_directory_name(std::string_view serial);

// camera_directory_name() of each, made unique in order: a name already taken (two cameras
// with one serial, or two serials that sanitise alike) gets "-2", "-3", ... appended.
std::vector<std::string> camera_directory_names(const std::vector<std::string> &serials);

} // namespace polarctl
