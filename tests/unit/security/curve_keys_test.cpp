// CURVE key files (security/curve_keys.h): Z85 validation, the zcert text polarctl keygen
// writes and pyzmq reads, and the permission rule of secret key files.
#include "security/curve_keys.h"

#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include "child_process.h"

namespace polar::security {
namespace {

namespace fs = std::filesystem;

// libzmq's own CurveZMQ test vectors (doc/zmq_curve.txt): two real key pairs.
constexpr const char *kServerPublic = "rq:rM>}U?@Lns47E1%kR.o@n%FcmmsL/@{H8]yf7";
constexpr const char *kServerSecret = "JTKVSB%%)wK0E.X)V>+}o?pNmC{O&4W4b!Ni{Lh6";
constexpr const char *kClientPublic = "Yne@$w-vo<fVvi]a<NY6T1ed:M$fCG*[IaLV{hID";
constexpr const char *kClientSecret = "D:)Q[IlAW!ahhC2ac:9*A}h:p?([4%wOTJ%JR%cs";

class CurveKeys : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("polar-curve-keys-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string &name, const std::string &text, mode_t mode) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path, std::ios::binary) << text;
    EXPECT_EQ(::chmod(path.c_str(), mode), 0);
    return path;
  }
  static mode_t mode_of(const std::string &path) {
    struct stat st {};
    EXPECT_EQ(::stat(path.c_str(), &st), 0) << path;
    return st.st_mode & 07777;
  }
  fs::path dir_;
};

TEST(Z85Key, AcceptsFortyCharactersOfZ85ThatDecodeTo32Bytes) {
  EXPECT_TRUE(valid_z85_key(kServerPublic));
  EXPECT_TRUE(valid_z85_key(kClientSecret));
  EXPECT_FALSE(valid_z85_key(""));
  EXPECT_FALSE(valid_z85_key(std::string(kServerPublic).substr(0, 39)));
  EXPECT_FALSE(valid_z85_key(std::string(kServerPublic) + "0"));
  // Characters outside the alphabet: blank, quote, comma, backslash, ~ and a non-ASCII byte.
  for (char bad : {' ', '"', ',', '\\', '~', '\x80', '\'', '_', '|', ';', '`'}) {
    std::string key = kServerPublic;
    key[17] = bad;
    EXPECT_FALSE(valid_z85_key(key)) << int(static_cast<unsigned char>(bad));
  }
  // "#####" is 85^5 - 1, more than 32 bits: all Z85 characters, yet no key.
  EXPECT_FALSE(valid_z85_key(std::string("#####") + std::string(kServerPublic).substr(5)));
  EXPECT_TRUE(valid_z85_key(std::string("%nSc0") + std::string(kServerPublic).substr(5))); // 0xFFFFFFFF
  EXPECT_FALSE(valid_z85_key(std::string("%nSc1") + std::string(kServerPublic).substr(5))); // 2^32
}

TEST(Z85Key, GeneratedPairsAreValidAndDistinct) {
  auto a = generate_key_pair(), b = generate_key_pair();
  ASSERT_TRUE(a.ok()) << a.message();
  ASSERT_TRUE(b.ok()) << b.message();
  EXPECT_TRUE(valid_z85_key(a->public_z85));
  EXPECT_TRUE(valid_z85_key(a->secret_z85));
  EXPECT_NE(a->public_z85, b->public_z85);
  EXPECT_NE(a->secret_z85, b->secret_z85);
}

TEST(Certificate, RoundTripsSecretAndPublicText) {
  const CurveKeyPair pair{kServerPublic, kServerSecret};
  const std::string secret_text = format_certificate(pair, true);
  const std::string public_text = format_certificate(pair, false);
  EXPECT_NE(secret_text.find("ZeroMQ CURVE **Secret** Certificate"), std::string::npos) << secret_text;
  EXPECT_NE(secret_text.find("    secret-key = \"" + std::string(kServerSecret) + "\"\n"), std::string::npos);
  EXPECT_NE(public_text.find("ZeroMQ CURVE Public Certificate"), std::string::npos) << public_text;
  EXPECT_EQ(public_text.find("secret-key"), std::string::npos) << public_text;
  EXPECT_EQ(public_text.find(kServerSecret), std::string::npos);

  auto secret = parse_certificate(secret_text, "s");
  ASSERT_TRUE(secret.ok()) << secret.message();
  EXPECT_EQ(secret->public_z85, kServerPublic);
  EXPECT_EQ(secret->secret_z85, kServerSecret);
  auto pub = parse_certificate(public_text, "p");
  ASSERT_TRUE(pub.ok()) << pub.message();
  EXPECT_EQ(pub->public_z85, kServerPublic);
  EXPECT_TRUE(pub->secret_z85.empty());
}

TEST(Certificate, ReadsCzmqTextWithMetadataAndSingleQuotes) {
  // As CZMQ's zcert_save writes it, with a metadata entry and CRLF line ends.
  const std::string text = "#   ****  Generated on 2015-02-04 14:53:24 by CZMQ  ****\r\n"
                           "#   ZeroMQ CURVE **Secret** Certificate\r\n\r\n"
                           "metadata\r\n    name = \"lab\"\r\ncurve\r\n"
                           "    public-key = '" + std::string(kClientPublic) + "'\r\n"
                           "    secret-key = \"" + std::string(kClientSecret) + "\"\r\n";
  auto keys = parse_certificate(text, "czmq.key_secret");
  ASSERT_TRUE(keys.ok()) << keys.message();
  EXPECT_EQ(keys->public_z85, kClientPublic);
  EXPECT_EQ(keys->secret_z85, kClientSecret);
}

TEST(Certificate, EveryMalformedTextIsRefusedNamingWhatIsWrong) {
  const std::string pub = std::string("    public-key = \"") + kServerPublic + "\"\n";
  const std::string sec = std::string("    secret-key = \"") + kServerSecret + "\"\n";
  const struct {
    std::string text, expected;
  } cases[] = {
      {"", "c.key: no public-key in a 'curve' section"},
      {"metadata\n", "c.key: no public-key in a 'curve' section"},
      {"curve\n    public-key = \"short\"\n", "c.key:2: public-key is not a CURVE key: expected 40 characters of Z85 (got 5 characters)"},
      {"curve\n    public-key = \"" + std::string(39, 'a') + "~\"\n", "(got 40 characters, not all of the Z85 alphabet)"},
      {"curve\n" + pub + pub, "c.key:3: public-key again (first at line 2): at most once"},
      {"curve\n" + pub + "    colour = \"red\"\n", "c.key:3: unknown key 'colour' in 'curve': accepted are public-key and secret-key"},
      {"keys\n" + pub, "c.key:1: unknown section 'keys': a certificate has 'metadata' and 'curve'"},
      {"public-key = \"" + std::string(kServerPublic) + "\"\n", "c.key:1: 'public-key = \""},
      {"curve\n    public-key\n", "c.key:2: 'public-key' is not 'NAME = \"VALUE\"'"},
      {"curve\n" + std::string("    public-key = \"") + kClientPublic + "\"\n" + sec,
       "c.key: public-key (line 2) is not the public key of secret-key (line 3)"},
      {std::string("curve\n    public-key = \"a\0b\"\n", 28), "c.key:2: a NUL byte"},
  };
  for (const auto &c : cases) {
    auto r = parse_certificate(c.text, "c.key");
    ASSERT_FALSE(r.ok()) << c.expected;
    EXPECT_NE(r.message().find(c.expected), std::string::npos) << "expected '" << c.expected << "' in: " << r.message();
  }
}

TEST_F(CurveKeys, SecretKeyFilesReadableOrWritableByOthersAreRefused) {
  const std::string text = format_certificate({kServerPublic, kServerSecret}, true);
  for (mode_t mode : {0604, 0644, 0602, 0601, 0666}) {
    const std::string path = write("server.key_secret", text, mode);
    auto r = load_secret_certificate(path);
    ASSERT_FALSE(r.ok()) << std::oct << mode;
    char octal[8];
    std::snprintf(octal, sizeof octal, "%04o", unsigned(mode));
    EXPECT_NE(r.message().find("'" + path + "' has mode " + octal), std::string::npos) << r.message();
    EXPECT_NE(r.message().find("`chmod 600 " + path + "`"), std::string::npos) << r.message();
  }
  for (mode_t mode : {0600, 0400, 0640}) {
    auto r = load_secret_certificate(write("server.key_secret", text, mode));
    ASSERT_TRUE(r.ok()) << std::oct << mode << ": " << r.message();
    EXPECT_EQ(r->secret_z85, kServerSecret);
  }
}

TEST_F(CurveKeys, PublicAndSecretFilesAreTold) {
  const CurveKeyPair pair{kServerPublic, kServerSecret};
  const std::string public_path = write("server.key", format_certificate(pair, false), 0644);
  const std::string secret_path = write("server.key_secret", format_certificate(pair, true), 0600);
  auto not_secret = load_secret_certificate(public_path);
  ASSERT_FALSE(not_secret.ok());
  EXPECT_NE(not_secret.message().find(public_path + ": no secret-key: this is a public certificate"),
            std::string::npos)
      << not_secret.message();
  for (const auto &path : {public_path, secret_path}) {
    auto pub = load_public_certificate(path);
    ASSERT_TRUE(pub.ok()) << pub.message();
    EXPECT_EQ(pub->public_z85, kServerPublic);
    EXPECT_TRUE(pub->secret_z85.empty()) << path;
  }
  auto missing = load_public_certificate((dir_ / "none.key").string());
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.message().find("none.key"), std::string::npos) << missing.message();
  EXPECT_NE(missing.message().find("No such file"), std::string::npos) << missing.message();
  auto directory = load_secret_certificate(dir_.string());
  EXPECT_FALSE(directory.ok());
}

TEST(CertificatePath, PublicFileIsTheSecretPathWithoutSecret) {
  EXPECT_EQ(public_certificate_path("/etc/polard/keys/server.key_secret"), "/etc/polard/keys/server.key");
  EXPECT_EQ(public_certificate_path("server.key"), "server.key");
  EXPECT_EQ(public_certificate_path("_secret"), "_secret");
}

TEST_F(CurveKeys, WriteKeyPairSetsModesAndRefusesToReplace) {
  auto pair = generate_key_pair();
  ASSERT_TRUE(pair.ok()) << pair.message();
  const std::string prefix = (dir_ / "client").string();
  const mode_t old_umask = ::umask(0); // modes must not depend on the umask
  const Status written = write_key_pair(prefix, *pair, false);
  ::umask(old_umask);
  ASSERT_TRUE(written.ok()) << written.message();
  EXPECT_EQ(mode_of(prefix + ".key"), 0644u);
  EXPECT_EQ(mode_of(prefix + ".key_secret"), 0600u);
  auto secret = load_secret_certificate(prefix + ".key_secret");
  ASSERT_TRUE(secret.ok()) << secret.message();
  EXPECT_EQ(secret->public_z85, pair->public_z85);
  EXPECT_EQ(secret->secret_z85, pair->secret_z85);
  auto pub = load_public_certificate(prefix + ".key");
  ASSERT_TRUE(pub.ok()) << pub.message();
  EXPECT_EQ(pub->public_z85, pair->public_z85);

  auto other = generate_key_pair();
  ASSERT_TRUE(other.ok());
  const Status again = write_key_pair(prefix, *other, false);
  ASSERT_FALSE(again.ok());
  EXPECT_NE(again.message().find("exists already"), std::string::npos) << again.message();
  EXPECT_EQ(load_public_certificate(prefix + ".key")->public_z85, pair->public_z85) << "the old key is kept";

  ::umask(077);
  const Status forced = write_key_pair(prefix, *other, true);
  ::umask(old_umask);
  ASSERT_TRUE(forced.ok()) << forced.message();
  EXPECT_EQ(load_public_certificate(prefix + ".key")->public_z85, other->public_z85);
  EXPECT_EQ(mode_of(prefix + ".key"), 0644u);
  // Only the two files: no temporary file left behind.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 2);

  EXPECT_FALSE(write_key_pair(prefix + "-x", {pair->public_z85, ""}, false).ok()) << "a pair needs its secret";
  const Status no_dir = write_key_pair((dir_ / "missing" / "k").string(), *pair, false);
  ASSERT_FALSE(no_dir.ok());
  EXPECT_NE(no_dir.message().find("No such file or directory"), std::string::npos) << no_dir.message();
}

// pyzmq's zmq.auth.load_certificate (what the Python subscriber uses) reads our files.
TEST_F(CurveKeys, PyzmqLoadCertificateReadsOurFiles) {
  if (test::run_command({"/usr/bin/python3", "-c", "import zmq.auth"}).exit_code != 0)
    GTEST_SKIP() << "/usr/bin/python3 has no pyzmq (python3-zmq)";
  const std::string prefix = (dir_ / "py").string();
  ASSERT_TRUE(write_key_pair(prefix, {kClientPublic, kClientSecret}, false).ok());
  const std::string script = "import zmq.auth, sys\n"
                             "p, s = zmq.auth.load_certificate(sys.argv[1] + '.key_secret')\n"
                             "q, n = zmq.auth.load_certificate(sys.argv[1] + '.key')\n"
                             "print(p.decode(), s.decode(), q.decode(), n)\n";
  auto r = test::run_command({"/usr/bin/python3", "-c", script, prefix});
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(r.out, std::string(kClientPublic) + " " + kClientSecret + " " + kClientPublic + " None\n");
}

// And the reverse: files pyzmq's zmq.auth.create_certificates writes load here.
TEST_F(CurveKeys, PyzmqCreateCertificatesFilesLoad) {
  if (test::run_command({"/usr/bin/python3", "-c", "import zmq.auth"}).exit_code != 0)
    GTEST_SKIP() << "/usr/bin/python3 has no pyzmq (python3-zmq)";
  auto r = test::run_command({"/usr/bin/python3", "-c",
                              "import zmq.auth, sys\n"
                              "p, s = zmq.auth.create_certificates(sys.argv[1], 'made')\n"
                              "pub, sec = zmq.auth.load_certificate(s)\n"
                              "print(pub.decode() + ' ' + sec.decode(), end='')\n",
                              dir_.string()});
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const std::string secret_path = (dir_ / "made.key_secret").string();
  ASSERT_EQ(::chmod(secret_path.c_str(), 0600), 0); // pyzmq leaves the umask's mode
  auto secret = load_secret_certificate(secret_path);
  ASSERT_TRUE(secret.ok()) << secret.message();
  EXPECT_EQ(secret->public_z85 + " " + secret->secret_z85, r.out);
  auto pub = load_public_certificate(public_certificate_path(secret_path));
  ASSERT_TRUE(pub.ok()) << pub.message();
  EXPECT_EQ(pub->public_z85, secret->public_z85);
}

} // namespace
} // namespace polar::security
