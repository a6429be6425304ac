#include "views/json_text.h"

#include <google/protobuf/util/json_util.h>

namespace polar::views {

std::string json_of(const google::protobuf::Message &message, bool compact) {
  std::string out;
  google::protobuf::util::JsonPrintOptions o;
  o.add_whitespace = !compact;
  o.preserve_proto_field_names = true;
  (void)google::protobuf::util::MessageToJsonString(message, &out, o);
  return out;
}

} // namespace polar::views
