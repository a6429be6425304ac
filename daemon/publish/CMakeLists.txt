# publish: ZeroMQ PUB of the frame streams (CURVE, subscriber tracking), plane encoding,
# protobuf's log routed to ours.
# libzmq comes through cppzmq's own imported target (plain include directory), not
# PkgConfig::ZMQ: libzmq.pc's "-isystem /usr/include/mit-krb5" landed in the include
# directories on the first configure and in the compile options on every later one, so
# the first re-configure of a build tree recompiled everything.
polar_layer_library(publish
  SOURCES
    frame_publisher.cpp
    plane_encoding.cpp
    protobuf_log.cpp
    subscriber_tracker.cpp
  LIBS polar_proto cppzmq)
