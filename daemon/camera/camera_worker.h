#pragma once
// The camera worker: what `polard --camera-worker` runs (daemon/main.cpp dispatches to it
// before anything else). It reads its camera config and options from the socket it was
// given (fd 3, see worker_channel.h), runs a CameraRunner (the in-process camera loop)
// and forwards to its parent: frames (through a FrameRing in shared memory), state
// changes, a status snapshot every 200 ms, feature request results and its log lines.
// It exits when the parent closes the socket or goes (PR_SET_PDEATHSIG) or sends stop;
// dying of a fatal signal, it first gives the camera's GigE Vision control back
// (send_control_release() in aravis_camera.h), so its successor need not wait for the
// camera's heartbeat timeout.
// Everything here may be subverted by hostile network input (Aravis parses it): the
// parent validates what it receives (worker_messages.h) and restarts a worker that dies.
namespace polar::camera {

inline constexpr int kWorkerSocketFd = 3;

// Runs the worker on `socket_fd` until the parent goes; returns the exit status (0 when
// told to stop or the socket closed, 2 when no valid start message came).
int run_camera_worker(int socket_fd = kWorkerSocketFd);

} // namespace polar::camera
