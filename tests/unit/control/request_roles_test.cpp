// The role each control request needs and the refusal's wording (proto/README.md §5):
// every request kind against every role, a key no longer in the table, and a kind the
// list does not know needing control.
#include <gtest/gtest.h>
#include <optional>
#include <string>

#include "control/request_roles.h"

namespace {

using namespace polar;
using namespace polar::control;
using security::Role;

std::optional<security::AuthorizedKey> key(Role role, const std::string &name) {
  return security::AuthorizedKey{"Yne@$w-vo<fVvi]a<NY6T1ed:M$fCG*[IaLV{hID", role, name, "authorized_keys:2"};
}

TEST(RequestRoles, EachKindNeedsItsRole) {
  EXPECT_EQ(role_needed(v1::Request::kStatus), Role::Read);
  EXPECT_EQ(role_needed(v1::Request::kSnapshot), Role::Read);
  EXPECT_EQ(role_needed(v1::Request::kGetFeature), Role::Read);
  EXPECT_EQ(role_needed(v1::Request::kSetFeature), Role::Control);
  EXPECT_EQ(role_needed(v1::Request::kReloadConfig), Role::Control);
  // Recordings write files on polard's disk: operator (control) only.
  EXPECT_EQ(role_needed(v1::Request::kStartRecording), Role::Control);
  EXPECT_EQ(role_needed(v1::Request::kStopRecording), Role::Control);
  EXPECT_EQ(request_kind_name(v1::Request::kStartRecording), "start_recording");
  EXPECT_EQ(request_kind_name(v1::Request::kStopRecording), "stop_recording");
  // A trigger makes the camera take a frame: control.
  EXPECT_EQ(role_needed(v1::Request::kTrigger), Role::Control);
  EXPECT_EQ(request_kind_name(v1::Request::kTrigger), "trigger");
  // A kind nobody listed yet changes something until shown otherwise. (18: the next field
  // number, as a kind added later would be; 99 lies outside the enum's values, which
  // clang's -fsanitize=enum rightly calls undefined.)
  EXPECT_EQ(role_needed(v1::Request::BODY_NOT_SET), Role::Control);
  EXPECT_EQ(role_needed(v1::Request::BodyCase(18)), Role::Control);
  EXPECT_EQ(request_kind_name(v1::Request::kGetFeature), "get_feature");
  EXPECT_EQ(request_kind_name(v1::Request::BodyCase(18)), "request");
}

TEST(RequestRoles, EveryRoleAgainstEveryKind) {
  const v1::Request::BodyCase kinds[] = {v1::Request::kStatus, v1::Request::kSnapshot, v1::Request::kGetFeature,
                                         v1::Request::kSetFeature, v1::Request::kReloadConfig,
                                         v1::Request::kStartRecording, v1::Request::kStopRecording};
  for (Role role : {Role::Subscribe, Role::Read, Role::Control})
    for (auto kind : kinds) {
      const auto refusal = role_refusal(kind, "Yne@$w-vo<fVvi]a<NY6T1ed:M$fCG*[IaLV{hID", key(role, "k"));
      const bool allowed = int(role) >= int(role_needed(kind));
      EXPECT_EQ(!refusal.has_value(), allowed) << security::role_name(role) << " " << request_kind_name(kind);
      if (refusal) {
        EXPECT_EQ(refusal->code, v1::ERROR_CODE_PERMISSION_DENIED);
        EXPECT_EQ(refusal->field, "role");
      }
    }
}

TEST(RequestRoles, TheRefusalNamesTheRoleNeededAndTheKeysRole) {
  auto r = role_refusal(v1::Request::kSnapshot, "Yne@$w-vo<fVvi]a<NY6T1ed:M$fCG*[IaLV{hID",
                        key(Role::Subscribe, "alice-laptop"));
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->message, "role read needed for snapshot; key 'alice-laptop' has role subscribe");
  r = role_refusal(v1::Request::kSetFeature, "Yne@$w-vo<fVvi]a<NY6T1ed:M$fCG*[IaLV{hID", key(Role::Read, "lab"));
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->message, "role control needed for set_feature; key 'lab' has role read");
}

TEST(RequestRoles, AKeyNoLongerInTheTableIsRefusedEvenStatusNamingItsStart) {
  const auto r = role_refusal(v1::Request::kStatus, "Yne@$w-vo<fVvi]a<NY6T1ed:M$fCG*[IaLV{hID", std::nullopt);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->code, v1::ERROR_CODE_PERMISSION_DENIED);
  EXPECT_EQ(r->message, "role read needed for status; key Yne@$w-v\u2026 is no longer authorised");
  // No User-Id at all (cannot happen with CURVE, but must not pass either).
  EXPECT_TRUE(role_refusal(v1::Request::kStatus, "", std::nullopt).has_value());
}

} // namespace
