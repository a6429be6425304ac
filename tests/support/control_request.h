#pragma once
// One control request to a running polard from an integration test, as a DEALER client
// (empty delimiter frame, then the Request); a missing or unparsable reply is a test failure.
#include <array>
#include <chrono>
#include <iterator>
#include <string>
#include <string_view>
#include <vector>

#include <gtest/gtest.h>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "polar/v1/control.pb.h"

namespace polar::test {

inline v1::Reply ask_control(zmq::context_t &context, const std::string &endpoint, const v1::Request &request,
                             std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
  zmq::socket_t dealer(context, zmq::socket_type::dealer);
  dealer.set(zmq::sockopt::linger, 0);
  dealer.set(zmq::sockopt::rcvtimeo, int(timeout.count()));
  dealer.connect(endpoint);
  std::string bytes;
  request.SerializeToString(&bytes);
  std::array<zmq::const_buffer, 2> parts = {zmq::buffer(std::string_view()), zmq::buffer(bytes)};
  EXPECT_TRUE(zmq::send_multipart(dealer, parts));
  std::vector<zmq::message_t> reply;
  v1::Reply r;
  if (!zmq::recv_multipart(dealer, std::back_inserter(reply)) || reply.empty())
    ADD_FAILURE() << "no control reply from " << endpoint;
  else
    EXPECT_TRUE(r.ParseFromArray(reply.back().data(), int(reply.back().size()))) << "unparsable control reply";
  return r;
}

inline v1::StatusReply ask_status(zmq::context_t &context, const std::string &endpoint) {
  v1::Request request;
  request.set_request_id(1);
  request.mutable_status();
  return ask_control(context, endpoint, request).status();
}

} // namespace polar::test
