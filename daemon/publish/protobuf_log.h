#pragma once
// libprotobuf writes its own diagnostics to stderr. Some are provoked by clients (a
// control request whose string field holds invalid UTF-8 logs one line per request
// before the parse fails and the client gets an error reply), so a client could flood
// the journal. Route them through our logger instead: parse diagnostics at debug level,
// anything else at its own level.
namespace polar::publish {

// Installs the handler for the whole process; call once at start-up.
void route_protobuf_log();

} // namespace polar::publish
