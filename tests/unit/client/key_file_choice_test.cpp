// Which key files a polarctl command uses (client/key_file_choice.h): options first, then
// --serial's config for the server key and $POLARCTL_CLIENT_KEY / ~/.config for the client key.
#include <gtest/gtest.h>

#include "key_file_choice.h"

namespace polarctl {
namespace {

TEST(KeyFileChoice, NoServerKeyIsTheNullMechanismAndIgnoresTheClientDefaults) {
  KeyFileInputs in;
  in.client_key_env = "/keys/env.key_secret";
  in.home_default = "/home/u/.config/polarctl/client.key_secret";
  in.home_default_exists = true;
  auto chosen = choose_key_files(in);
  ASSERT_TRUE(chosen.ok()) << chosen.message();
  EXPECT_FALSE(chosen->has_value());
}

TEST(KeyFileChoice, AClientKeyWithoutAServerKeyIsRefused) {
  KeyFileInputs in;
  in.client_key_option = "/keys/me.key_secret";
  auto chosen = choose_key_files(in);
  ASSERT_FALSE(chosen.ok());
  EXPECT_NE(chosen.message().find("--client-key needs --server-key"), std::string::npos) << chosen.message();
}

TEST(KeyFileChoice, OptionsWinOverEveryDefault) {
  KeyFileInputs in;
  in.server_key_option = "/keys/server.key";
  in.client_key_option = "/keys/me.key_secret";
  in.config_server_secret_key = "/etc/polard/keys/other.key_secret";
  in.config_path = "/etc/polard/S.conf";
  in.client_key_env = "/keys/env.key_secret";
  in.home_default = "/home/u/.config/polarctl/client.key_secret";
  in.home_default_exists = true;
  auto chosen = choose_key_files(in);
  ASSERT_TRUE(chosen.ok() && chosen->has_value()) << chosen.message();
  EXPECT_EQ((*chosen)->server_key, "/keys/server.key");
  EXPECT_EQ((*chosen)->server_key_from, "--server-key");
  EXPECT_EQ((*chosen)->client_key, "/keys/me.key_secret");
  EXPECT_EQ((*chosen)->client_key_from, "--client-key");
}

TEST(KeyFileChoice, SerialConfigGivesThePublicFileBesideTheServerSecret) {
  KeyFileInputs in;
  in.config_server_secret_key = "/etc/polard/keys/server.key_secret";
  in.config_path = "/etc/polard/S.conf";
  in.client_key_env = "/keys/env.key_secret";
  auto chosen = choose_key_files(in);
  ASSERT_TRUE(chosen.ok() && chosen->has_value()) << chosen.message();
  EXPECT_EQ((*chosen)->server_key, "/etc/polard/keys/server.key");
  EXPECT_EQ((*chosen)->server_key_from, "/etc/polard/S.conf [security] server_secret_key");
  EXPECT_EQ((*chosen)->client_key, "/keys/env.key_secret");
  EXPECT_EQ((*chosen)->client_key_from, "$POLARCTL_CLIENT_KEY");
}

TEST(KeyFileChoice, TheHomeDefaultIsUsedOnlyWhenItExists) {
  KeyFileInputs in;
  in.server_key_option = "/keys/server.key";
  in.home_default = "/home/u/.config/polarctl/client.key_secret";
  in.home_default_exists = true;
  auto chosen = choose_key_files(in);
  ASSERT_TRUE(chosen.ok() && chosen->has_value()) << chosen.message();
  EXPECT_EQ((*chosen)->client_key, in.home_default);

  in.home_default_exists = false;
  chosen = choose_key_files(in);
  ASSERT_FALSE(chosen.ok());
  for (const char *text : {"no client key", "--client-key", "$POLARCTL_CLIENT_KEY",
                           "polarctl keygen /home/u/.config/polarctl/client`"})
    EXPECT_NE(chosen.message().find(text), std::string::npos) << text << " not in: " << chosen.message();
}

} // namespace
} // namespace polarctl
