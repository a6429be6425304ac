// The authorised keys (security/authorized_keys.h): the line format, every refusal with
// FILE:LINE, the directory form, world-writable files and folders, and the roles.
#include "security/authorized_keys.h"

#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

namespace polar::security {
namespace {

namespace fs = std::filesystem;

constexpr const char *kKeyA = "Yne@$w-vo<fVvi]a<NY6T1ed:M$fCG*[IaLV{hID";
constexpr const char *kKeyB = "rq:rM>}U?@Lns47E1%kR.o@n%FcmmsL/@{H8]yf7";
// Keys that are no one's: any 40 characters of Z85 are a public key; one with a '#' in it,
// which must not start a comment.
constexpr const char *kKeyC = "JTKVSB%%)wK0E.X)V>+}o?pNmC{O&4W4b!Ni{Lh6";
constexpr const char *kKeyHash = "D:)Q[IlAW!ahhC2ac:9*A}h:p?([4#wOTJ%JR%cs";

std::string must_fail(const std::string &text) {
  auto r = parse_authorized_keys(text, "keys");
  EXPECT_FALSE(r.ok()) << text;
  return r.message();
}

TEST(Roles, NamesParseAndEachRoleIncludesTheOnesBefore) {
  for (Role role : {Role::Subscribe, Role::Read, Role::Control})
    EXPECT_EQ(parse_role(role_name(role)), role);
  EXPECT_EQ(role_name(Role::Read), "read");
  EXPECT_FALSE(parse_role("Read"));
  EXPECT_FALSE(parse_role("admin"));
  EXPECT_FALSE(parse_role(""));
  EXPECT_TRUE(role_includes(Role::Control, Role::Subscribe));
  EXPECT_TRUE(role_includes(Role::Control, Role::Read));
  EXPECT_TRUE(role_includes(Role::Read, Role::Read));
  EXPECT_TRUE(role_includes(Role::Read, Role::Subscribe));
  EXPECT_FALSE(role_includes(Role::Read, Role::Control));
  EXPECT_FALSE(role_includes(Role::Subscribe, Role::Read));
}

TEST(AuthorizedKeysText, ReadsKeysRolesNamesAndComments) {
  const std::string text = std::string("# role   key   name\n\n   \t\n") + "control  " + kKeyA + "  lab-script\r\n" +
                           "\tread\t" + kKeyB + "\talice@laptop.2  # since 2026-12\n" + "  # an indented comment\n" +
                           "subscribe " + kKeyHash + " ws-3 #no newline at the end";
  auto r = parse_authorized_keys(text, "/etc/polard/authorized_keys");
  ASSERT_TRUE(r.ok()) << r.message();
  ASSERT_EQ(r->size(), 3u);
  EXPECT_EQ(r->keys()[0].role, Role::Control);
  EXPECT_EQ(r->keys()[0].name, "lab-script");
  EXPECT_EQ(r->keys()[0].origin, "/etc/polard/authorized_keys:4");
  EXPECT_EQ(r->keys()[1].name, "alice@laptop.2");
  EXPECT_EQ(r->keys()[1].role, Role::Read);
  EXPECT_EQ(r->keys()[2].public_z85, kKeyHash) << "a '#' inside a key is part of it";
  EXPECT_EQ(r->keys()[2].name, "ws-3");
}

TEST(AuthorizedKeysText, LookupIsByKeyAndByName) {
  auto r = parse_authorized_keys(std::string("read ") + kKeyA + " a\ncontrol " + kKeyB + " b\n", "k");
  ASSERT_TRUE(r.ok()) << r.message();
  ASSERT_NE(r->find(kKeyB), nullptr);
  EXPECT_EQ(r->find(kKeyB)->name, "b");
  EXPECT_EQ(r->find(kKeyC), nullptr);
  EXPECT_EQ(r->find(""), nullptr);
  ASSERT_NE(r->find_by_name("a"), nullptr);
  EXPECT_EQ(r->find_by_name("a")->public_z85, kKeyA);
  auto empty = parse_authorized_keys("# nobody yet\n", "k");
  ASSERT_TRUE(empty.ok());
  EXPECT_TRUE(empty->empty());
}

TEST(AuthorizedKeysText, EveryMistakeNamesFileLineAndWhatIsAccepted) {
  const std::string a = kKeyA, b = kKeyB;
  EXPECT_EQ(must_fail("read " + a + "\n"),
            "keys:1: 2 fields, expected 'ROLE KEY NAME': ROLE subscribe, read or control; KEY a client's public key "
            "(40 characters of Z85, as in its .key file); NAME 1-64 of A-Z a-z 0-9 . _ @ -");
  EXPECT_NE(must_fail("\n\nread\n").find("keys:3: 1 field, expected 'ROLE KEY NAME'"), std::string::npos);
  EXPECT_EQ(must_fail("admin " + a + " x\n"), "keys:1: role 'admin' is not one of subscribe, read, control");
  EXPECT_EQ(must_fail("read " + a.substr(0, 39) + " x\n"),
            "keys:1: key '" + a.substr(0, 39) +
                "' is not a CURVE public key: expected 40 characters of Z85 (got 39), the public-key of the "
                "client's .key file");
  EXPECT_NE(must_fail("read \"" + a + "\" x\n").find("(got 42)"), std::string::npos) << "no quotes around keys";
  EXPECT_NE(must_fail("read " + std::string(200, 'k') + " x\n").find("'" + std::string(48, 'k') + "...'"),
            std::string::npos)
      << "a long field is cut short in the message";
  EXPECT_EQ(must_fail("read " + a + " alice/laptop\n"),
            "keys:1: name 'alice/laptop' is not 1-64 of A-Z a-z 0-9 . _ @ -");
  EXPECT_NE(must_fail("read " + a + " " + std::string(65, 'n') + "\n").find("is not 1-64"), std::string::npos);
  EXPECT_TRUE(parse_authorized_keys("read " + a + " " + std::string(64, 'n') + "\n", "keys").ok());
  EXPECT_EQ(must_fail("read " + a + " alice laptop\n"),
            "keys:1: 'laptop' after the name: a line is 'ROLE KEY NAME', a name has no blanks, a comment starts "
            "with '#'");
  EXPECT_EQ(must_fail("read " + a + " one\ncontrol " + a + " two\n"),
            "keys:2: key " + a + " is already authorised at keys:1 (as 'one'): each key at most once, with one role");
  EXPECT_EQ(must_fail("read " + a + " one\nread " + b + " one\n"),
            "keys:2: name 'one' is already used at keys:1: each name at most once (it names the key in logs and "
            "status)");
  EXPECT_EQ(must_fail(std::string("read x\0y z\n", 11)), "keys:1: a NUL byte; an authorised keys file is text");
  EXPECT_NE(must_fail("subscribe " + a + " ws_3#\n").find("name 'ws_3#' is not"), std::string::npos);
}

class AuthorizedKeysFiles : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("polar-authorized-keys-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "keys.d");
    ::chmod((dir_ / "keys.d").c_str(), 0755);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string &name, const std::string &text, mode_t mode = 0644) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path, std::ios::binary) << text;
    EXPECT_EQ(::chmod(path.c_str(), mode), 0);
    return path;
  }
  fs::path dir_;
};

TEST_F(AuthorizedKeysFiles, AFileIsReadAndAWorldWritableOneRefused) {
  const std::string path = write("authorized_keys", std::string("read ") + kKeyA + " alice\n");
  auto r = load_authorized_keys(path);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r->find(kKeyA)->origin, path + ":1");
  ASSERT_EQ(::chmod(path.c_str(), 0666), 0);
  auto open = load_authorized_keys(path);
  ASSERT_FALSE(open.ok());
  EXPECT_EQ(open.message(), "authorised keys file '" + path + "' is writable by everyone (mode 0666): anyone could "
                            "add a key; run `chmod o-w " + path + "`");
  ASSERT_EQ(::chmod(path.c_str(), 0660), 0);
  EXPECT_TRUE(load_authorized_keys(path).ok()) << "group-writable is the admin's choice";
  auto missing = load_authorized_keys((dir_ / "none").string());
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.message().find((dir_ / "none").string() + "': No such file or directory"), std::string::npos)
      << missing.message();
  auto bad = load_authorized_keys(write("bad", "read nokey alice\n"));
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.message().find((dir_ / "bad").string() + ":1: key 'nokey'"), std::string::npos) << bad.message();
}

TEST_F(AuthorizedKeysFiles, ADirectoryIsReadInNameOrderSkippingHiddenAndBackupFiles) {
  write("keys.d/20-bob", std::string("control ") + kKeyB + " bob\n");
  write("keys.d/10-alice", std::string("read ") + kKeyA + " alice\n");
  write("keys.d/.30-hidden", "this is not read\n");
  write("keys.d/20-bob~", "nor this\n");
  fs::create_directories(dir_ / "keys.d" / "sub");
  auto r = load_authorized_keys((dir_ / "keys.d").string());
  ASSERT_TRUE(r.ok()) << r.message();
  ASSERT_EQ(r->size(), 2u);
  EXPECT_EQ(r->keys()[0].name, "alice");
  EXPECT_EQ(r->keys()[1].name, "bob");
  EXPECT_EQ(r->keys()[1].origin, (dir_ / "keys.d" / "20-bob").string() + ":1");

  // One key in two files: both places named.
  write("keys.d/30-again", std::string("# bob's key again\nsubscribe ") + kKeyB + " bob-2\n");
  auto twice = load_authorized_keys((dir_ / "keys.d").string());
  ASSERT_FALSE(twice.ok());
  EXPECT_NE(twice.message().find((dir_ / "keys.d" / "30-again").string() + ":2: key " + kKeyB +
                                 " is already authorised at " + (dir_ / "keys.d" / "20-bob").string() + ":1"),
            std::string::npos)
      << twice.message();
  fs::remove(dir_ / "keys.d" / "30-again");

  // A world-writable file in it, and the directory itself.
  ASSERT_EQ(::chmod((dir_ / "keys.d" / "20-bob").c_str(), 0646), 0);
  auto open_file = load_authorized_keys((dir_ / "keys.d").string());
  ASSERT_FALSE(open_file.ok());
  EXPECT_NE(open_file.message().find("20-bob' is writable by everyone (mode 0646)"), std::string::npos)
      << open_file.message();
  ASSERT_EQ(::chmod((dir_ / "keys.d" / "20-bob").c_str(), 0644), 0);
  ASSERT_EQ(::chmod((dir_ / "keys.d").c_str(), 01777), 0);
  auto open_dir = load_authorized_keys((dir_ / "keys.d").string());
  ASSERT_FALSE(open_dir.ok());
  EXPECT_EQ(open_dir.message(), "authorised keys directory '" + (dir_ / "keys.d").string() +
                                    "' is writable by everyone (mode 1777): anyone could add a key; run `chmod o-w " +
                                    (dir_ / "keys.d").string() + "`");
  ASSERT_EQ(::chmod((dir_ / "keys.d").c_str(), 0755), 0);
  EXPECT_TRUE(load_authorized_keys((dir_ / "keys.d").string()).ok());
}

TEST_F(AuthorizedKeysFiles, AFifoIsRefusedWithoutBlocking) {
  const std::string fifo = (dir_ / "fifo").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  auto r = load_authorized_keys(fifo);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find(fifo), std::string::npos) << r.message();
}

} // namespace
} // namespace polar::security
