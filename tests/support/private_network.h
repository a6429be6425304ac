#pragma once
// A private network namespace for tests that must not meet another process's sockets
// (fake cameras own UDP 3956 of an address) or that spray loopback with hostile packets.
#include <optional>
#include <string>

namespace polar::test {

// Moves the calling thread (and so every thread and child process it starts afterwards)
// into a new network namespace with its loopback up. Call it before any thread exists —
// a ZeroMQ context's I/O threads included — since a namespace is per thread. Returns why
// it could not (no CAP_SYS_ADMIN, no user namespaces...), for GTEST_SKIP; nullopt once in.
// Calling it again is a no-op.
std::optional<std::string> enter_private_network();

} // namespace polar::test
