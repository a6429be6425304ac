// The [security] files of a config (security/security_files.h): off, loaded, and each
// refusal naming the [security] key and the file.
#include "security/security_files.h"

#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

namespace polar::security {
namespace {

namespace fs = std::filesystem;

constexpr const char *kServerPublic = "rq:rM>}U?@Lns47E1%kR.o@n%FcmmsL/@{H8]yf7";
constexpr const char *kServerSecret = "JTKVSB%%)wK0E.X)V>+}o?pNmC{O&4W4b!Ni{Lh6";
constexpr const char *kClientPublic = "Yne@$w-vo<fVvi]a<NY6T1ed:M$fCG*[IaLV{hID";

class SecurityFiles : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("polar-security-files-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    ASSERT_TRUE(write_key_pair((dir_ / "server").string(), {kServerPublic, kServerSecret}, false).ok());
    keys_ = (dir_ / "authorized_keys").string();
    std::ofstream(keys_) << "read " << kClientPublic << " alice\n";
    ::chmod(keys_.c_str(), 0644);
    config_.server_secret_key = (dir_ / "server.key_secret").string();
    config_.authorized_keys = keys_;
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
  std::string keys_;
  SecurityConfig config_;
};

TEST_F(SecurityFiles, OffWithoutAServerKey) {
  auto r = load_security(SecurityConfig{});
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_FALSE(r->has_value());
}

TEST_F(SecurityFiles, LoadsTheServerKeyAndTheAuthorisedKeys) {
  auto r = load_security(config_);
  ASSERT_TRUE(r.ok()) << r.message();
  ASSERT_TRUE(r->has_value());
  EXPECT_EQ((*r)->server.public_z85, kServerPublic);
  EXPECT_EQ((*r)->server.secret_z85, kServerSecret);
  ASSERT_EQ((*r)->keys.size(), 1u);
  EXPECT_EQ((*r)->keys.find(kClientPublic)->name, "alice");
}

TEST_F(SecurityFiles, EachBadFileIsNamedWithItsKey) {
  ::chmod(config_.server_secret_key.c_str(), 0644);
  auto open_secret = load_security(config_);
  ASSERT_FALSE(open_secret.ok());
  EXPECT_EQ(open_secret.message().rfind("[security] server_secret_key: secret key file '" + config_.server_secret_key +
                                            "' has mode 0644",
                                        0),
            0u)
      << open_secret.message();
  ::chmod(config_.server_secret_key.c_str(), 0600);

  SecurityConfig public_only = config_;
  public_only.server_secret_key = (dir_ / "server.key").string();
  auto not_secret = load_security(public_only);
  ASSERT_FALSE(not_secret.ok());
  EXPECT_NE(not_secret.message().find("[security] server_secret_key: " + public_only.server_secret_key +
                                      ": no secret-key"),
            std::string::npos)
      << not_secret.message();

  std::ofstream(keys_) << "reader " << kClientPublic << " alice\n";
  auto bad_keys = load_security(config_);
  ASSERT_FALSE(bad_keys.ok());
  EXPECT_EQ(bad_keys.message(), "[security] authorized_keys: " + keys_ +
                                    ":1: role 'reader' is not one of subscribe, read, control");

  SecurityConfig half = config_;
  half.authorized_keys.clear();
  auto missing = load_security(half);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.message().find("without authorized_keys"), std::string::npos) << missing.message();
}

} // namespace
} // namespace polar::security
