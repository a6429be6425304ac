// The snapshot's zip: read back with libarchive and with Python's zipfile (another
// implementation), the bytes equal what went in, deflated; bad names refused.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <unistd.h>

#include "child_process.h"
#include "unzipped_files.h"
#include "views/zip_archive.h"

namespace polar::views {
namespace {

namespace fs = std::filesystem;

EncodedFiles some_files() {
  std::mt19937 rng(1818);
  std::vector<std::uint8_t> noise(100000);
  for (auto &b : noise)
    b = std::uint8_t(rng());
  const std::string text = "{\n  \"frame_id\": \"42\"\n}\n";
  return {{"raw.png", noise},
          {"metadata.json", std::vector<std::uint8_t>(text.begin(), text.end())},
          {"zeros.tiff", std::vector<std::uint8_t>(200000, 0)},
          {"empty.txt", {}}};
}

TEST(ZipArchive, LibarchiveReadsBackEveryFile) {
  const EncodedFiles files = some_files();
  auto zip = zip_archive(files, "polard-SIM-0001-42");
  ASSERT_TRUE(zip.ok()) << zip.message();
  ASSERT_GE(zip->size(), 4u);
  EXPECT_EQ(std::string(zip->begin(), zip->begin() + 4), std::string("PK\x03\x04", 4));
  const EncodedFiles back = test::unzipped_files(*zip);
  ASSERT_EQ(back.size(), files.size());
  for (std::size_t i = 0; i < files.size(); ++i) {
    EXPECT_EQ(back[i].first, "polard-SIM-0001-42/" + files[i].first);
    EXPECT_EQ(back[i].second, files[i].second) << files[i].first;
  }
  // Deflated: 200 kB of zeros take far less than that.
  EXPECT_LT(zip->size(), 100000u + 20000u) << "the zeros were stored, not deflated";
}

TEST(ZipArchive, PythonZipfileReadsItDeflated) {
  if (test::run_command({"/usr/bin/python3", "-c", "import zipfile, zlib"}).exit_code != 0)
    GTEST_SKIP() << "/usr/bin/python3 (with zipfile and zlib) is absent";
  const EncodedFiles files = some_files();
  auto zip = zip_archive(files, "snap");
  ASSERT_TRUE(zip.ok()) << zip.message();
  const fs::path dir = fs::temp_directory_path() / ("polar-zip-test-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  {
    std::ofstream f(dir / "snap.zip", std::ios::binary);
    f.write(reinterpret_cast<const char *>(zip->data()), std::streamsize(zip->size()));
  }
  // testzip() checks every CRC; the listing says each member's method; extractall writes them.
  const std::string script = "import sys, zipfile\n"
                             "z = zipfile.ZipFile(sys.argv[1] + '/snap.zip')\n"
                             "assert z.testzip() is None, z.testzip()\n"
                             "for i in z.infolist():\n"
                             "    print(i.filename, i.file_size, 'deflated' if i.compress_type == zipfile.ZIP_DEFLATED else i.compress_type)\n"
                             "z.extractall(sys.argv[1] + '/out')\n";
  auto r = test::run_command({"/usr/bin/python3", "-c", script, dir.string()});
  ASSERT_EQ(r.exit_code, 0) << r.out;
  std::string want;
  for (const auto &[name, bytes] : files)
    want += "snap/" + name + " " + std::to_string(bytes.size()) + " deflated\n";
  EXPECT_EQ(r.out, want);
  for (const auto &[name, bytes] : files) {
    std::ifstream f(dir / "out" / "snap" / name, std::ios::binary);
    ASSERT_TRUE(f) << name;
    const std::vector<std::uint8_t> got{std::istreambuf_iterator<char>(f), {}};
    EXPECT_EQ(got, bytes) << name;
  }
  fs::remove_all(dir);
}

TEST(ZipArchive, AnEmptyListIsAnEmptyZip) {
  auto zip = zip_archive({}, "nothing");
  ASSERT_TRUE(zip.ok()) << zip.message();
  EXPECT_TRUE(test::unzipped_files(*zip).empty());
}

TEST(ZipArchive, BadNamesAreRefusedAndNamed) {
  const std::vector<std::uint8_t> b = {1, 2, 3};
  for (const std::string &bad : std::vector<std::string>{"", ".", "..", "a/b", "../x", "/etc", "a\\b", std::string("a\nb"), std::string("a\0b", 3)}) {
    auto zip = zip_archive({{bad, b}}, "folder");
    EXPECT_FALSE(zip.ok()) << "file name '" << bad << "' was accepted";
    EXPECT_NE(zip.message().find("plain file name"), std::string::npos) << zip.message();
    auto folder = zip_archive({{"ok.txt", b}}, bad);
    EXPECT_FALSE(folder.ok()) << "folder name '" << bad << "' was accepted";
    EXPECT_NE(folder.message().find("folder"), std::string::npos) << folder.message();
  }
  auto twice = zip_archive({{"a.txt", b}, {"a.txt", b}}, "folder");
  ASSERT_FALSE(twice.ok());
  EXPECT_NE(twice.message().find("'a.txt' appears twice"), std::string::npos) << twice.message();
  EXPECT_TRUE(zip_archive({{"a.txt", b}, {"A.txt", b}, {"..a", b}}, "folder").ok());
}

} // namespace
} // namespace polar::views
