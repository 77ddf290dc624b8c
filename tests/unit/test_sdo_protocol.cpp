// drivers/canopen/sdo_protocol.hpp against CiA 301 7.2.4.3: every expected byte below is written
// by hand from the protocol's bit tables (ccs/scs in bits 7..5; e, s, n, t, c as the spec names
// them), not produced by the code under test.

#include <gtest/gtest.h>

#include <array>
#include <cstdint>

#include "drivers/canopen/sdo_protocol.hpp"

namespace antisway::drivers::canopen::sdo {
namespace {

TEST(SdoProtocol, InitiateCommandBytes) {
  EXPECT_EQ(ccs::kInitiateUpload << 5, 0x40);    // initiate upload request
  EXPECT_EQ(scs::kInitiateDownload << 5, 0x60);  // initiate download response
  // Expedited download, size indicated: 1, 2, 3, 4 bytes.
  EXPECT_EQ(expedited_initiate(ccs::kInitiateDownload, 1), 0x2F);
  EXPECT_EQ(expedited_initiate(ccs::kInitiateDownload, 2), 0x2B);
  EXPECT_EQ(expedited_initiate(ccs::kInitiateDownload, 3), 0x27);
  EXPECT_EQ(expedited_initiate(ccs::kInitiateDownload, 4), 0x23);
  // Expedited upload response: 0x4F (1 byte), 0x4B (2), 0x47 (3), 0x43 (4).
  EXPECT_EQ(expedited_initiate(scs::kInitiateUpload, 1), 0x4F);
  EXPECT_EQ(expedited_initiate(scs::kInitiateUpload, 4), 0x43);
  // Segmented, size indicated: download request 0x21, upload response 0x41.
  EXPECT_EQ(segmented_initiate(ccs::kInitiateDownload), 0x21);
  EXPECT_EQ(segmented_initiate(scs::kInitiateUpload), 0x41);
}

TEST(SdoProtocol, DecodesInitiateBits) {
  EXPECT_EQ(command_specifier(0x2B), ccs::kInitiateDownload);
  EXPECT_EQ(command_specifier(0x4F), scs::kInitiateUpload);
  EXPECT_EQ(command_specifier(0x80), scs::kAbort);
  EXPECT_EQ(command_specifier(0xC0), ccs::kBlockDownload);  // 110: block download
  EXPECT_TRUE(expedited(0x2B));
  EXPECT_TRUE(size_indicated(0x2B));
  EXPECT_FALSE(expedited(0x21));
  EXPECT_TRUE(size_indicated(0x21));
  EXPECT_EQ(expedited_bytes(0x2F), 1u);
  EXPECT_EQ(expedited_bytes(0x2B), 2u);
  EXPECT_EQ(expedited_bytes(0x43), 4u);
  EXPECT_EQ(expedited_bytes(0x42), 4u);  // e = 1, s = 0: size not indicated, all four bytes
}

TEST(SdoProtocol, SegmentCommandBytes) {
  // Download segment: ccs 0, t, n = unused bytes, c = last. 7 bytes, toggle 0: 0x00; toggle 1,
  // 3 bytes, last: 0001 1001 = 0x19.
  EXPECT_EQ(segment(ccs::kDownloadSegment, false, 7, false), 0x00);
  EXPECT_EQ(segment(ccs::kDownloadSegment, true, 3, true), 0x19);
  EXPECT_EQ(segment(ccs::kDownloadSegment, false, 1, true), 0x0D);
  // Upload segment response (scs 0) of 7 bytes, toggle 1, not last: 0x10.
  EXPECT_EQ(segment(scs::kUploadSegment, true, 7, false), 0x10);
  // Acknowledges: download segment response 0x20 / 0x30, upload segment request 0x60 / 0x70.
  EXPECT_EQ(segment_ack(scs::kDownloadSegment, false), 0x20);
  EXPECT_EQ(segment_ack(scs::kDownloadSegment, true), 0x30);
  EXPECT_EQ(segment_ack(ccs::kUploadSegment, false), 0x60);
  EXPECT_EQ(segment_ack(ccs::kUploadSegment, true), 0x70);
  EXPECT_TRUE(toggle(0x19));
  EXPECT_FALSE(toggle(0x0D));
  EXPECT_EQ(segment_bytes(0x19), 3u);
  EXPECT_EQ(segment_bytes(0x00), 7u);
  EXPECT_EQ(segment_bytes(0x0D), 1u);
  EXPECT_TRUE(last_segment(0x0D));
  EXPECT_FALSE(last_segment(0x10));
}

TEST(SdoProtocol, AbortFrameLayout) {
  // Abort 0x06020000 (object does not exist) of 0x6041 sub 0 from node 5's server (0x585).
  const CanFrame f = abort_frame(0x585, 0x6041, 0x00, 0x06020000);
  EXPECT_EQ(f.id, 0x585u);
  EXPECT_EQ(f.len, 8);
  const std::array<std::uint8_t, 8> expected = {0x80, 0x41, 0x60, 0x00, 0x00, 0x00, 0x02, 0x06};
  EXPECT_EQ(f.data, expected);
  EXPECT_EQ(index_of(f), 0x6041);
  EXPECT_EQ(subindex_of(f), 0x00);
  EXPECT_EQ(get_u32(f, kExpeditedOffset), 0x06020000u);
}

TEST(SdoProtocol, MultiplexerAndSizeAreLittleEndian) {
  CanFrame f = frame(0x601, segmented_initiate(ccs::kInitiateDownload));
  put_multiplexer(f, 0x1018, 0x02);
  put_u32(f, kExpeditedOffset, 300);  // 0x0000012C
  const std::array<std::uint8_t, 8> expected = {0x21, 0x18, 0x10, 0x02, 0x2C, 0x01, 0x00, 0x00};
  EXPECT_EQ(f.data, expected);
  EXPECT_EQ(f.id, 0x601u);
}

}  // namespace
}  // namespace antisway::drivers::canopen::sdo
