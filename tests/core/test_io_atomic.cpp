// Atomic writes: an existing file is kept unless replacing is asked for, permissions survive a
// replacement, and a failed write leaves nothing behind.
#include <gtest/gtest.h>

#include "io_fixtures.hpp"

TEST(IoAtomic, ExistingFileIsRefusedAndLeftByteIdentical) {
  TempDir dir;
  const Bytes original = {'k', 'e', 'e', 'p', ' ', 'm', 'e'};
  write_bytes(dir / "out.jpg", original);
  try {
    retarget::save_photo(dir / "out.jpg", photo_of(noise(8, 8, 3, SampleType::u8, 1)));
    ADD_FAILURE() << "overwrote without permission";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::io);
    EXPECT_EQ(std::string(e.what()), (dir / "out.jpg").string() + " exists (use --overwrite to replace it)");
  }
  EXPECT_EQ(read_bytes(dir / "out.jpg"), original);
  EXPECT_THROW(retarget::write_file_atomically(dir / "out.jpg", "new", false), Error);
  EXPECT_EQ(read_bytes(dir / "out.jpg"), original);
  EXPECT_EQ(dir.listing(), std::vector<std::string>{"out.jpg"});

  retarget::save_photo(dir / "out.jpg", photo_of(noise(8, 8, 3, SampleType::u8, 1)), {95, true});
  EXPECT_EQ(retarget::load_photo(dir / "out.jpg").pixels.width(), 8);
  EXPECT_EQ(dir.listing(), std::vector<std::string>{"out.jpg"});
}

TEST(IoAtomic, ReplacingKeepsPermissions) {
  TempDir dir;
  write_bytes(dir / "plan.json", {'{', '}'});
  fs::permissions(dir / "plan.json", fs::perms::owner_read | fs::perms::owner_write);
  retarget::write_file_atomically(dir / "plan.json", "{\"a\":1}", true);
  EXPECT_EQ(read_bytes(dir / "plan.json"), (Bytes{'{', '"', 'a', '"', ':', '1', '}'}));
  EXPECT_EQ(fs::status(dir / "plan.json").permissions() & fs::perms::all,
            fs::perms::owner_read | fs::perms::owner_write);
}

TEST(IoAtomic, FailedWritesLeaveNothingBehind) {
  TempDir dir;
  const Photo p = photo_of(noise(32, 32, 3, SampleType::u8, 1));
  // The destination folder does not exist.
  try {
    retarget::save_photo(dir / "missing" / "x.png", p);
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::io);
    EXPECT_NE(std::string(e.what()).find((dir / "missing" / "x.png").string()), std::string::npos)
        << e.what();
  }
  EXPECT_TRUE(dir.listing().empty());
  // The write itself fails half-way (file size limit), after the temporary was created.
  ::signal(SIGXFSZ, SIG_IGN);
  rlimit old{};
  ::getrlimit(RLIMIT_FSIZE, &old);
  rlimit small = old;
  small.rlim_cur = 1000;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  std::string error;
  try {
    retarget::write_file_atomically(dir / "big.bin", std::string(100000, 'x'), false);
  } catch (const Error& e) {
    error = e.what();
  }
  ::setrlimit(RLIMIT_FSIZE, &old);
  EXPECT_NE(error.find("cannot write"), std::string::npos) << error;
  EXPECT_TRUE(dir.listing().empty());
  // A read-only folder (root ignores permissions, so only meaningful for other users).
  if (::geteuid() != 0) {
    fs::create_directory(dir / "ro");
    fs::permissions(dir / "ro", fs::perms::owner_read | fs::perms::owner_exec);
    EXPECT_THROW(retarget::save_photo(dir / "ro" / "x.jpg", p), Error);
    fs::permissions(dir / "ro", fs::perms::owner_all);
    EXPECT_TRUE(fs::is_empty(dir / "ro"));
  }
}
