// The byte writer and reader: a record written is read back value for value; truncation,
// counts beyond the bytes and a failed check name the source and the byte offset.

#include "base/byte_io.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

namespace vp::io {
namespace {

TEST(ByteIoTest, WhatIsWrittenReadsBack) {
  ByteWriter out;
  out.PutRaw("MAGIC");
  out.Put<std::uint32_t>(7);
  out.Put(-2.5);
  out.PutVector(std::vector<float>{1.5f, -0.0f, 3e38f});
  out.PutVector(std::vector<int>{});
  const float tail[2] = {4.0f, 5.0f};
  out.PutArray(tail, 2);
  EXPECT_EQ(out.bytes().size(), 5u + 4 + 8 + (8 + 12) + 8 + 8);

  const std::string bytes = out.Take();
  ByteReader in(bytes, "record");
  EXPECT_EQ(in.GetRaw(5, "magic"), "MAGIC");
  EXPECT_EQ(in.Get<std::uint32_t>("version"), 7u);
  EXPECT_EQ(in.Get<double>("x"), -2.5);
  EXPECT_EQ(in.GetVector<float>("v"), (std::vector<float>{1.5f, -0.0f, 3e38f}));
  EXPECT_TRUE(in.GetVector<int>("empty").empty());
  float back[2];
  in.GetArray(back, 2, "tail");
  EXPECT_EQ(back[1], 5.0f);
  EXPECT_TRUE(in.AtEnd());
}

TEST(ByteIoTest, TruncationNamesSourceFieldAndOffset) {
  ByteWriter out;
  out.Put<std::uint32_t>(1);
  out.Put<std::uint16_t>(2);
  const std::string bytes = out.Take();
  ByteReader in(bytes, "f.bin");
  in.Get<std::uint32_t>("a");
  try {
    in.Get<std::uint32_t>("b");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "f.bin: byte 4: truncated while reading b");
  }
}

TEST(ByteIoTest, ACountBeyondTheBytesFailsBeforeAllocating) {
  ByteWriter out;
  out.Put<std::uint64_t>(std::uint64_t(1) << 60);  // 2^60 floats claimed, none present
  const std::string bytes = out.Take();
  ByteReader in(bytes, "f.bin");
  EXPECT_THROW(in.GetVector<float>("v"), ConfigError);
}

TEST(ByteIoTest, FailAtNamesTheGivenOffset) {
  const std::string bytes(16, '\0');
  ByteReader in(bytes, "f.bin");
  try {
    in.FailAt(12, "value nan is not finite");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "f.bin: byte 12: value nan is not finite");
  }
}

}  // namespace
}  // namespace vp::io
