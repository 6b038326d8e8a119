// Native recording: byte layout, round trips, writer buffer rules, and the
// reader's errors on truncated, foreign, future-version and corrupt files.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <string>
#include <vector>

#include "mpcal/crc32.h"
#include "mpcal/recording.h"
#include "util.hpp"

namespace
{

mpcal_rec_header header()
{
	mpcal_rec_header h;
	std::memset(&h, 0, sizeof(h));
	h.flags = MPCAL_REC_HF_RESAMPLED | MPCAL_REC_HF_KF_ON | MPCAL_REC_HF_CALIBRATED;
	h.start_t_ns = 0x1122334455667788ull;
	h.start_realtime_ns = 1700000000123456789ull;
	h.smpl_prd = 0x0007;
	h.sens_avg = 0x0402;
	h.msc_ctrl = 0x0006;
	h.gyro_range_dps = 300;
	h.sensor_rate_nominal_uhz = 204800000u;
	h.sensor_rate_true_uhz = 204812345u;
	h.output_rate_uhz = 200000000u;
	std::strcpy(h.firmware_version, "adisd 0.1.0 (g1234abc)");
	std::strcpy(h.calibration_id, "unit42-2026-12-13T15:00:00Z");
	std::strcpy(h.source, "emu:paper39");
	return h;
}

struct MemSink {
	std::vector<uint8_t> bytes;
	int fail_next = 0;
	static int sink(void *ctx, const void *data, size_t len)
	{
		auto *m = static_cast<MemSink *>(ctx);
		if (m->fail_next) {
			int rc = m->fail_next;
			m->fail_next = 0;
			return rc;
		}
		const auto *p = static_cast<const uint8_t *>(data);
		m->bytes.insert(m->bytes.end(), p, p + len);
		return 0;
	}
};

struct MemSource {
	const std::vector<uint8_t> *bytes;
	size_t pos = 0;
	size_t chunk = 1000000; // short reads, as a pipe gives them
	bool fail = false;
	static long source(void *ctx, void *buf, size_t len)
	{
		auto *m = static_cast<MemSource *>(ctx);
		if (m->fail)
			return -1;
		size_t n = std::min({len, m->chunk, m->bytes->size() - m->pos});
		if (n)
			std::memcpy(buf, m->bytes->data() + m->pos, n);
		m->pos += n;
		return static_cast<long>(n);
	}
};

mpcal_sample full_sample(uint32_t seq, fmt_test::Lcg &rng)
{
	mpcal_sample s = fmt_test::native_sample(seq, 1000000000ull + 5000000ull * seq, rng);
	s.flags = MPCAL_SF_RESAMPLED | MPCAL_SF_KF_ON | (seq % 7 == 0 ? MPCAL_SF_EA : 0u);
	s.present |= MPCAL_P_KF_ALL | MPCAL_P_STATUS;
	s.status = static_cast<uint16_t>(rng.next());
	s.kf_sat = static_cast<uint16_t>(rng.next() & 0x1FF);
	s.raw[MPCAL_RAW_GYRO_Y] |= 0x4000; // EA kept as read
	for (int i = 0; i < 3; i++) {
		s.kf_acc[i] = static_cast<int32_t>(rng.next());
		s.kf_vel[i] = static_cast<int32_t>(rng.next());
		s.kf_pos[i] = static_cast<int32_t>(rng.next());
	}
	s.accel[0] = INT32_MIN;
	s.gyro[2] = INT32_MAX;
	return s;
}

std::vector<uint8_t> make_file(size_t nsamples, std::vector<mpcal_sample> *samples = nullptr)
{
	std::vector<uint8_t> buf(MPCAL_REC_HEADER_SIZE + 16 * MPCAL_REC_RECORD_SIZE);
	MemSink sink;
	mpcal_rec_writer w;
	EXPECT_EQ(mpcal_rec_writer_init(&w, buf.data(), buf.size(), MemSink::sink, &sink), 0);
	mpcal_rec_header h = header();
	EXPECT_EQ(mpcal_rec_writer_header(&w, &h), 0);
	fmt_test::Lcg rng(21);
	for (size_t k = 0; k < nsamples; k++) {
		mpcal_sample s = full_sample(static_cast<uint32_t>(k), rng);
		if (samples)
			samples->push_back(s);
		int rc = mpcal_rec_writer_sample(&w, &s);
		if (rc == MPCAL_REC_E_FULL) {
			EXPECT_EQ(mpcal_rec_writer_flush(&w), 0);
			rc = mpcal_rec_writer_sample(&w, &s);
		}
		EXPECT_EQ(rc, 0);
	}
	EXPECT_EQ(mpcal_rec_writer_flush(&w), 0);
	return sink.bytes;
}

int open_mem(mpcal_rec_reader &r, MemSource &src)
{
	return mpcal_rec_reader_open(&r, MemSource::source, &src);
}

uint16_t le16(const uint8_t *p)
{
	return static_cast<uint16_t>(p[0] | (p[1] << 8));
}
uint32_t le32(const uint8_t *p)
{
	return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) |
	       (static_cast<uint32_t>(p[2]) << 16) | (static_cast<uint32_t>(p[3]) << 24);
}
void put32(uint8_t *p, uint32_t v)
{
	for (int i = 0; i < 4; i++)
		p[i] = static_cast<uint8_t>(v >> (8 * i));
}

} // namespace

TEST(Recording, Crc32IsTheStandardOne)
{
	EXPECT_EQ(mpcal_crc32("123456789", 9), 0xCBF43926u);
	EXPECT_EQ(mpcal_crc32("", 0), 0u);
}

TEST(Recording, HeaderByteLayout)
{
	mpcal_rec_header h = header();
	uint8_t b[MPCAL_REC_HEADER_SIZE];
	mpcal_rec_encode_header(&h, b);
	EXPECT_EQ(0, std::memcmp(b, "MPCALREC", 8));
	EXPECT_EQ(le16(&b[8]), 1);
	EXPECT_EQ(le16(&b[10]), 256);
	EXPECT_EQ(le16(&b[12]), 128);
	EXPECT_EQ(le16(&b[14]), 7);
	EXPECT_EQ(le32(&b[16]), 0x55667788u);
	EXPECT_EQ(le32(&b[20]), 0x11223344u);
	EXPECT_EQ(le16(&b[32]), 0x0007);
	EXPECT_EQ(le16(&b[34]), 0x0402);
	EXPECT_EQ(le16(&b[36]), 0x0006);
	EXPECT_EQ(le16(&b[38]), 300);
	EXPECT_EQ(le32(&b[40]), 204800000u);
	EXPECT_EQ(le32(&b[44]), 204812345u);
	EXPECT_EQ(le32(&b[48]), 200000000u);
	EXPECT_STREQ(reinterpret_cast<const char *>(&b[56]), "adisd 0.1.0 (g1234abc)");
	EXPECT_STREQ(reinterpret_cast<const char *>(&b[88]), "unit42-2026-12-13T15:00:00Z");
	EXPECT_STREQ(reinterpret_cast<const char *>(&b[152]), "emu:paper39");
	for (int i = 184; i < 252; i++)
		EXPECT_EQ(b[i], 0) << i;
	EXPECT_EQ(le32(&b[252]), mpcal_crc32(b, 252));
}

TEST(Recording, SampleAndEventByteLayout)
{
	mpcal_sample s;
	std::memset(&s, 0, sizeof(s));
	s.seq = 0xA1B2C3D4;
	s.t_ns = 0x0102030405060708ull;
	s.flags = 0x00010203;
	s.present = 0x0001FFFF;
	s.status = 0x1234;
	s.kf_sat = 0x01FF;
	for (int i = 0; i < MPCAL_RAW_COUNT; i++)
		s.raw[i] = static_cast<uint16_t>(0x8000 + i);
	s.accel[0] = -1;
	s.gyro[1] = 0x7FFFFFFF;
	s.kf_acc[2] = 5;
	s.kf_vel[0] = 6;
	s.kf_pos[2] = -7;
	uint8_t b[MPCAL_REC_RECORD_SIZE];
	mpcal_rec_encode_sample(&s, b);
	EXPECT_EQ(b[0], MPCAL_REC_SAMPLE);
	EXPECT_EQ(le32(&b[4]), 0xA1B2C3D4u);
	EXPECT_EQ(le32(&b[8]), 0x05060708u);
	EXPECT_EQ(le32(&b[16]), 0x00010203u);
	EXPECT_EQ(le32(&b[20]), 0x0001FFFFu);
	EXPECT_EQ(le16(&b[24]), 0x1234);
	EXPECT_EQ(le16(&b[26]), 0x01FF);
	for (int i = 0; i < MPCAL_RAW_COUNT; i++)
		EXPECT_EQ(le16(&b[28 + 2 * i]), 0x8000 + i);
	EXPECT_EQ(le32(&b[52]), 0xFFFFFFFFu);
	EXPECT_EQ(le32(&b[68]), 0x7FFFFFFFu);
	EXPECT_EQ(le32(&b[84]), 5u);
	EXPECT_EQ(le32(&b[88]), 6u);
	EXPECT_EQ(le32(&b[108]), static_cast<uint32_t>(-7));
	for (int i = 112; i < 124; i++)
		EXPECT_EQ(b[i], 0) << i;
	EXPECT_EQ(le32(&b[124]), mpcal_crc32(b, 124));

	mpcal_rec_event e;
	std::memset(&e, 0, sizeof(e));
	e.code = MPCAL_EV_RECOVERY;
	e.seq = 77;
	e.t_ns = 99;
	e.value = 3;
	e.value2 = 4;
	std::strcpy(e.text, "sensor answered all ones; re-initialised");
	mpcal_rec_encode_event(&e, b);
	EXPECT_EQ(b[0], MPCAL_REC_EVENT);
	EXPECT_EQ(le16(&b[2]), MPCAL_EV_RECOVERY);
	EXPECT_EQ(le32(&b[4]), 77u);
	EXPECT_EQ(le32(&b[8]), 99u);
	EXPECT_EQ(le32(&b[16]), 3u);
	EXPECT_EQ(le32(&b[20]), 4u);
	EXPECT_STREQ(reinterpret_cast<const char *>(&b[24]), e.text);
	EXPECT_EQ(le32(&b[124]), mpcal_crc32(b, 124));
}

TEST(Recording, RoundTripSamplesAndEvents)
{
	std::vector<uint8_t> buf(MPCAL_REC_HEADER_SIZE + 4 * MPCAL_REC_RECORD_SIZE);
	MemSink sink;
	mpcal_rec_writer w;
	ASSERT_EQ(mpcal_rec_writer_init(&w, buf.data(), buf.size(), MemSink::sink, &sink), 0);
	mpcal_rec_header h = header();
	ASSERT_EQ(mpcal_rec_writer_header(&w, &h), 0);
	fmt_test::Lcg rng(1);
	std::vector<mpcal_rec_item> items;
	for (uint32_t k = 0; k < 1000; k++) {
		mpcal_rec_item it;
		std::memset(&it, 0, sizeof(it));
		if (k % 100 == 50) {
			it.type = MPCAL_REC_EVENT;
			it.u.event.code = MPCAL_EV_GAP;
			it.u.event.seq = k;
			it.u.event.t_ns = 5000000ull * k;
			it.u.event.value = k / 100;
			std::snprintf(it.u.event.text, sizeof(it.u.event.text), "gap of %u samples",
			              k / 100);
		} else {
			it.type = MPCAL_REC_SAMPLE;
			it.u.sample = full_sample(k, rng);
		}
		items.push_back(it);
		int rc = it.type == MPCAL_REC_EVENT ? mpcal_rec_writer_event(&w, &it.u.event)
		                                    : mpcal_rec_writer_sample(&w, &it.u.sample);
		if (rc == MPCAL_REC_E_FULL) {
			ASSERT_EQ(mpcal_rec_writer_flush(&w), 0);
			rc = it.type == MPCAL_REC_EVENT ? mpcal_rec_writer_event(&w, &it.u.event)
			                                : mpcal_rec_writer_sample(&w, &it.u.sample);
		}
		ASSERT_EQ(rc, 0);
	}
	ASSERT_EQ(mpcal_rec_writer_flush(&w), 0);
	EXPECT_EQ(w.records, 1000u);
	EXPECT_GT(w.dropped, 0u)
	    << "the small buffer filled up and the retry after a flush succeeded";
	EXPECT_EQ(sink.bytes.size(), MPCAL_REC_HEADER_SIZE + (1000u + 0u) * MPCAL_REC_RECORD_SIZE);

	MemSource src{&sink.bytes};
	src.chunk = 77; // short reads must not matter
	mpcal_rec_reader r;
	ASSERT_EQ(open_mem(r, src), 0) << r.message;
	EXPECT_EQ(r.header.version, 1);
	EXPECT_EQ(r.header.flags, h.flags);
	EXPECT_EQ(r.header.start_t_ns, h.start_t_ns);
	EXPECT_EQ(r.header.start_realtime_ns, h.start_realtime_ns);
	EXPECT_EQ(r.header.smpl_prd, h.smpl_prd);
	EXPECT_EQ(r.header.sens_avg, h.sens_avg);
	EXPECT_EQ(r.header.msc_ctrl, h.msc_ctrl);
	EXPECT_EQ(r.header.gyro_range_dps, h.gyro_range_dps);
	EXPECT_EQ(r.header.sensor_rate_nominal_uhz, h.sensor_rate_nominal_uhz);
	EXPECT_EQ(r.header.sensor_rate_true_uhz, h.sensor_rate_true_uhz);
	EXPECT_EQ(r.header.output_rate_uhz, h.output_rate_uhz);
	EXPECT_STREQ(r.header.firmware_version, h.firmware_version);
	EXPECT_STREQ(r.header.calibration_id, h.calibration_id);
	EXPECT_STREQ(r.header.source, h.source);
	mpcal_rec_item it;
	size_t k = 0;
	int rc;
	while ((rc = mpcal_rec_read(&r, &it)) == 1) {
		ASSERT_LT(k, items.size());
		ASSERT_EQ(it.type, items[k].type);
		if (it.type == MPCAL_REC_SAMPLE) {
			fmt_test::expect_sample_eq(it.u.sample, items[k].u.sample);
		} else {
			EXPECT_EQ(it.u.event.code, items[k].u.event.code);
			EXPECT_EQ(it.u.event.seq, items[k].u.event.seq);
			EXPECT_EQ(it.u.event.t_ns, items[k].u.event.t_ns);
			EXPECT_EQ(it.u.event.value, items[k].u.event.value);
			EXPECT_STREQ(it.u.event.text, items[k].u.event.text);
		}
		k++;
	}
	EXPECT_EQ(rc, 0) << r.message;
	EXPECT_EQ(k, items.size());
	EXPECT_EQ(r.records, items.size());
}

TEST(Recording, WriterBufferRules)
{
	uint8_t small[100];
	mpcal_rec_writer w;
	EXPECT_EQ(mpcal_rec_writer_init(&w, small, sizeof(small), nullptr, nullptr),
	          MPCAL_REC_E_ARG);
	std::vector<uint8_t> buf(MPCAL_REC_HEADER_SIZE + 2 * MPCAL_REC_RECORD_SIZE);
	MemSink sink;
	ASSERT_EQ(mpcal_rec_writer_init(&w, buf.data(), buf.size(), MemSink::sink, &sink), 0);
	fmt_test::Lcg rng(2);
	mpcal_sample s = full_sample(0, rng);
	EXPECT_EQ(mpcal_rec_writer_sample(&w, &s), MPCAL_REC_E_ORDER) << "header first";
	mpcal_rec_header h = header();
	h.gyro_range_dps = 100;
	EXPECT_EQ(mpcal_rec_writer_header(&w, &h), MPCAL_REC_E_HEADER);
	h = header();
	ASSERT_EQ(mpcal_rec_writer_header(&w, &h), 0);
	EXPECT_EQ(mpcal_rec_writer_header(&w, &h), MPCAL_REC_E_ORDER) << "only one header";
	EXPECT_EQ(mpcal_rec_writer_sample(&w, &s), 0);
	EXPECT_EQ(mpcal_rec_writer_sample(&w, &s), 0);
	EXPECT_EQ(mpcal_rec_writer_sample(&w, &s), MPCAL_REC_E_FULL);
	EXPECT_EQ(w.dropped, 1u);
	EXPECT_TRUE(sink.bytes.empty()) << "appending never does I/O";
	sink.fail_next = -28; // ENOSPC
	EXPECT_EQ(mpcal_rec_writer_flush(&w), MPCAL_REC_E_IO);
	EXPECT_EQ(w.sink_error, -28);
	EXPECT_EQ(w.used, buf.size()) << "bytes stay pending after a failed flush";
	EXPECT_EQ(mpcal_rec_writer_flush(&w), 0);
	EXPECT_EQ(sink.bytes.size(), buf.size());
	EXPECT_EQ(w.bytes_out, buf.size());
	EXPECT_EQ(mpcal_rec_writer_flush(&w), 0) << "nothing pending";
	EXPECT_EQ(mpcal_rec_writer_sample(&w, &s), 0);
	EXPECT_EQ(w.records, 3u);

	// No sink: the caller must drain the buffer itself
	mpcal_rec_writer w2;
	ASSERT_EQ(mpcal_rec_writer_init(&w2, buf.data(), buf.size(), nullptr, nullptr), 0);
	ASSERT_EQ(mpcal_rec_writer_header(&w2, &h), 0);
	EXPECT_EQ(mpcal_rec_writer_flush(&w2), MPCAL_REC_E_ARG);
}

TEST(Recording, StdioSinkAndSource)
{
	FILE *fp = tmpfile();
	ASSERT_NE(fp, nullptr);
	std::vector<uint8_t> buf(MPCAL_REC_HEADER_SIZE + MPCAL_REC_RECORD_SIZE);
	mpcal_rec_writer w;
	ASSERT_EQ(mpcal_rec_writer_init(&w, buf.data(), buf.size(), mpcal_rec_sink_stdio, fp), 0);
	mpcal_rec_header h = header();
	ASSERT_EQ(mpcal_rec_writer_header(&w, &h), 0);
	fmt_test::Lcg rng(3);
	std::vector<mpcal_sample> in;
	for (uint32_t k = 0; k < 10; k++) {
		in.push_back(full_sample(k, rng));
		if (mpcal_rec_writer_sample(&w, &in.back()) == MPCAL_REC_E_FULL) {
			ASSERT_EQ(mpcal_rec_writer_flush(&w), 0);
			ASSERT_EQ(mpcal_rec_writer_sample(&w, &in.back()), 0);
		}
	}
	ASSERT_EQ(mpcal_rec_writer_flush(&w), 0);
	std::rewind(fp);
	mpcal_rec_reader r;
	ASSERT_EQ(mpcal_rec_reader_open_file(&r, fp), 0) << r.message;
	mpcal_rec_item it;
	for (const auto &s : in) {
		ASSERT_EQ(mpcal_rec_read(&r, &it), 1) << r.message;
		fmt_test::expect_sample_eq(it.u.sample, s);
	}
	EXPECT_EQ(mpcal_rec_read(&r, &it), 0);
	std::fclose(fp);
	EXPECT_EQ(mpcal_rec_reader_open_file(&r, nullptr), MPCAL_REC_E_ARG);
}

TEST(Recording, TruncatedFiles)
{
	std::vector<uint8_t> full = make_file(5);
	ASSERT_EQ(full.size(), 256u + 5u * 128u);
	struct Cut {
		size_t len;
		int open_rc;
		const char *msg;
	} cuts[] = {
	    {0, MPCAL_REC_E_TRUNCATED, "empty file"},
	    {7, MPCAL_REC_E_TRUNCATED, "after 7 of the 256"},
	    {100, MPCAL_REC_E_TRUNCATED, "after 100 of the 256"},
	    {255, MPCAL_REC_E_TRUNCATED, "after 255"},
	};
	for (const Cut &c : cuts) {
		std::vector<uint8_t> part(full.begin(), full.begin() + static_cast<long>(c.len));
		MemSource src{&part};
		mpcal_rec_reader r;
		EXPECT_EQ(open_mem(r, src), c.open_rc) << c.len;
		EXPECT_NE(std::string(r.message).find(c.msg), std::string::npos) << r.message;
		EXPECT_NE(std::string(r.message).find("truncated"), std::string::npos) << r.message;
	}
	// Inside a record
	std::vector<uint8_t> part(full.begin(), full.begin() + 256 + 2 * 128 + 57);
	MemSource src{&part};
	mpcal_rec_reader r;
	ASSERT_EQ(open_mem(r, src), 0);
	mpcal_rec_item it;
	EXPECT_EQ(mpcal_rec_read(&r, &it), 1);
	EXPECT_EQ(mpcal_rec_read(&r, &it), 1);
	EXPECT_EQ(mpcal_rec_read(&r, &it), MPCAL_REC_E_TRUNCATED);
	EXPECT_NE(std::string(r.message).find("57 bytes into record 2 (offset 512)"),
	          std::string::npos)
	    << r.message;
	EXPECT_EQ(mpcal_rec_read(&r, &it), MPCAL_REC_E_TRUNCATED) << "errors are sticky";
	// Exactly at a record boundary: clean end
	std::vector<uint8_t> whole(full.begin(), full.begin() + 256 + 2 * 128);
	MemSource src2{&whole};
	ASSERT_EQ(open_mem(r, src2), 0);
	EXPECT_EQ(mpcal_rec_read(&r, &it), 1);
	EXPECT_EQ(mpcal_rec_read(&r, &it), 1);
	EXPECT_EQ(mpcal_rec_read(&r, &it), 0);
}

TEST(Recording, BadMagicWrongVersionCorruption)
{
	std::vector<uint8_t> full = make_file(3);
	mpcal_rec_reader r;
	mpcal_rec_item it;
	{
		std::vector<uint8_t> b = full;
		b[0] = 'X';
		MemSource src{&b};
		EXPECT_EQ(open_mem(r, src), MPCAL_REC_E_BAD_MAGIC);
		EXPECT_NE(std::string(r.message).find("MPCALREC"), std::string::npos) << r.message;
		// a short foreign file is "not ours", not "truncated"
		std::vector<uint8_t> text = {'h', 'e', 'l', 'l', 'o', ',',
		                             'w', 'o', 'r', 'l', 'd', '\n'};
		MemSource src2{&text};
		EXPECT_EQ(open_mem(r, src2), MPCAL_REC_E_BAD_MAGIC);
	}
	{
		std::vector<uint8_t> b = full;
		b[8] = 2; // version 2
		MemSource src{&b};
		EXPECT_EQ(open_mem(r, src), MPCAL_REC_E_VERSION);
		EXPECT_NE(std::string(r.message).find("version 2, this reader knows version 1"),
		          std::string::npos)
		    << r.message;
	}
	{
		std::vector<uint8_t> b = full;
		b[60] ^= 0x01; // firmware string bit flip
		MemSource src{&b};
		EXPECT_EQ(open_mem(r, src), MPCAL_REC_E_CRC);
	}
	{
		std::vector<uint8_t> b = full;
		b[256 + 128 + 40] ^= 0x80; // second record, raw word
		MemSource src{&b};
		ASSERT_EQ(open_mem(r, src), 0);
		EXPECT_EQ(mpcal_rec_read(&r, &it), 1);
		EXPECT_EQ(mpcal_rec_read(&r, &it), MPCAL_REC_E_CRC);
		EXPECT_NE(std::string(r.message).find("record 1 at offset 384"), std::string::npos)
		    << r.message;
	}
	{
		std::vector<uint8_t> b = full;
		b[256] = 9; // unknown record type, CRC fixed up
		put32(&b[256 + 124], mpcal_crc32(&b[256], 124));
		MemSource src{&b};
		ASSERT_EQ(open_mem(r, src), 0);
		EXPECT_EQ(mpcal_rec_read(&r, &it), MPCAL_REC_E_BAD_RECORD);
		EXPECT_NE(std::string(r.message).find("type 9"), std::string::npos) << r.message;
	}
	{
		std::vector<uint8_t> b = full;
		b[38] = 99; // gyro range, CRC fixed up
		put32(&b[252], mpcal_crc32(b.data(), 252));
		MemSource src{&b};
		EXPECT_EQ(open_mem(r, src), MPCAL_REC_E_HEADER);
	}
	{
		std::vector<uint8_t> b = full;
		std::memset(&b[56], 'A', 32); // unterminated string
		put32(&b[252], mpcal_crc32(b.data(), 252));
		MemSource src{&b};
		EXPECT_EQ(open_mem(r, src), MPCAL_REC_E_HEADER);
	}
	{
		MemSource src{&full};
		src.fail = true;
		EXPECT_EQ(open_mem(r, src), MPCAL_REC_E_IO);
	}
}

TEST(Recording, LaterMinorRevisionWithLargerRecordsIsRead)
{
	// A writer of a later revision may append fields: header_size and
	// record_size grow, the first 256/128 bytes keep their meaning.
	std::vector<mpcal_sample> in;
	std::vector<uint8_t> v1 = make_file(3, &in);
	std::vector<uint8_t> b(v1.begin(), v1.begin() + 256);
	b[10] = 0x20; // header 288
	b[11] = 0x01;
	b[12] = 160; // records 160
	put32(&b[252], mpcal_crc32(b.data(), 252));
	b.resize(288, 0xEE);
	for (int k = 0; k < 3; k++) {
		b.insert(b.end(), v1.begin() + 256 + 128 * k, v1.begin() + 256 + 128 * (k + 1));
		b.insert(b.end(), 32, 0xEE);
	}
	MemSource src{&b};
	mpcal_rec_reader r;
	ASSERT_EQ(open_mem(r, src), 0) << r.message;
	EXPECT_EQ(r.header_size, 288);
	EXPECT_EQ(r.record_size, 160);
	mpcal_rec_item it;
	for (int k = 0; k < 3; k++) {
		ASSERT_EQ(mpcal_rec_read(&r, &it), 1) << r.message;
		fmt_test::expect_sample_eq(it.u.sample, in[static_cast<size_t>(k)]);
	}
	EXPECT_EQ(mpcal_rec_read(&r, &it), 0);
}

namespace
{

// Reads a whole file with skip_damaged: the sequence numbers of the samples that
// came through, and the damaged stretches (offset, bytes) reported on the way.
using Stretch = std::pair<uint64_t, uint64_t>;

struct Salvage {
	std::vector<uint32_t> seqs;
	std::vector<Stretch> damage;
	int end = 99;
};

Salvage salvage(const std::vector<uint8_t> &bytes, size_t chunk = 1000000)
{
	Salvage out;
	MemSource src{&bytes};
	src.chunk = chunk;
	mpcal_rec_reader r;
	EXPECT_EQ(open_mem(r, src), 0);
	r.skip_damaged = true;
	mpcal_rec_item it;
	for (int guard = 0; guard < 100000; guard++) {
		const int rc = mpcal_rec_read(&r, &it);
		if (rc == 1 && it.type == MPCAL_REC_SAMPLE)
			out.seqs.push_back(it.u.sample.seq);
		else if (rc == MPCAL_REC_DAMAGED)
			out.damage.emplace_back(r.damaged_offset, r.damaged_bytes);
		else if (rc <= 0) {
			out.end = rc;
			break;
		}
	}
	return out;
}

// The byte ranges [from, to) of bytes, one after the other.
std::vector<uint8_t> spliced(const std::vector<uint8_t> &bytes,
                             std::initializer_list<std::pair<size_t, size_t>> ranges)
{
	std::vector<uint8_t> out;
	for (const auto &r : ranges)
		for (size_t k = r.first; k < r.second; k++)
			out.push_back(bytes[k]);
	return out;
}

std::vector<uint32_t> seqs_without(size_t n, std::vector<uint32_t> missing)
{
	std::vector<uint32_t> v;
	for (uint32_t k = 0; k < n; k++)
		if (std::find(missing.begin(), missing.end(), k) == missing.end())
			v.push_back(k);
	return v;
}

} // namespace

TEST(Recording, DamagedRecordsAreSkippedAndReportedWhenAsked)
{
	const std::vector<uint8_t> full = make_file(40);
	const size_t rec0 = MPCAL_REC_HEADER_SIZE, R = MPCAL_REC_RECORD_SIZE;
	// one flipped bit in record 7: that record is lost, the rest read
	std::vector<uint8_t> flipped = full;
	flipped[rec0 + 7 * R + 40] ^= 0x10;
	Salvage s = salvage(flipped);
	EXPECT_EQ(s.end, 0);
	EXPECT_EQ(s.seqs, seqs_without(40, {7}));
	ASSERT_EQ(s.damage.size(), 1u);
	EXPECT_EQ(s.damage[0], Stretch(rec0 + 7 * R, R));
	// without skip_damaged the old behaviour: an error at record 7
	{
		MemSource src{&flipped};
		mpcal_rec_reader r;
		ASSERT_EQ(open_mem(r, src), 0);
		mpcal_rec_item it;
		int rc, n = 0;
		while ((rc = mpcal_rec_read(&r, &it)) == 1)
			n++;
		EXPECT_EQ(n, 7);
		EXPECT_EQ(rc, MPCAL_REC_E_CRC);
	}
	// a torn write: 50 bytes of record 12 reached the disk, then writing resumed
	// with record 13 (disk full and back): record 12 lost, 13 onwards read
	const std::vector<uint8_t> torn =
	    spliced(full, {{0, rec0 + 12 * R + 50}, {rec0 + 13 * R, full.size()}});
	s = salvage(torn, 77); // and short reads, as from a pipe
	EXPECT_EQ(s.end, 0);
	EXPECT_EQ(s.seqs, seqs_without(40, {12}));
	ASSERT_EQ(s.damage.size(), 1u);
	EXPECT_EQ(s.damage[0], Stretch(rec0 + 12 * R, 50));
	// garbage inserted between records 20 and 21, and the file cut inside its last
	std::vector<uint8_t> junk = spliced(full, {{0, rec0 + 21 * R}});
	junk.resize(junk.size() + 333, 0xA5);
	const std::vector<uint8_t> rest = spliced(full, {{rec0 + 21 * R, full.size() - 60}});
	junk.resize(junk.size() + rest.size());
	std::copy(rest.begin(), rest.end(), junk.end() - static_cast<long>(rest.size()));
	s = salvage(junk);
	EXPECT_EQ(s.end, 0);
	EXPECT_EQ(s.seqs, seqs_without(40, {39}));
	ASSERT_EQ(s.damage.size(), 2u);
	EXPECT_EQ(s.damage[0], Stretch(rec0 + 21 * R, 333));
	EXPECT_EQ(s.damage[1], Stretch(rec0 + 21 * R + 333 + 18 * R, R - 60));
}

TEST(Recording, AFileOfGarbageIsReportedInBoundedSteps)
{
	// a header, then 1 MiB that holds no record: every call returns after at most
	// MPCAL_REC_RESYNC_MAX bytes, so a caller can give up early
	std::vector<uint8_t> bytes = make_file(0);
	bytes.resize(bytes.size() + (1u << 20), 0);
	MemSource src{&bytes};
	mpcal_rec_reader r;
	ASSERT_EQ(open_mem(r, src), 0);
	r.skip_damaged = true;
	mpcal_rec_item it;
	ASSERT_EQ(mpcal_rec_read(&r, &it), MPCAL_REC_DAMAGED);
	EXPECT_EQ(r.damaged_offset, MPCAL_REC_HEADER_SIZE);
	EXPECT_LE(r.damaged_bytes, MPCAL_REC_RESYNC_MAX);
	EXPECT_LE(r.offset, MPCAL_REC_HEADER_SIZE + MPCAL_REC_RESYNC_MAX + MPCAL_REC_RECORD_SIZE);
	int calls = 1, rc;
	while ((rc = mpcal_rec_read(&r, &it)) == MPCAL_REC_DAMAGED)
		calls++;
	EXPECT_EQ(rc, 0);
	EXPECT_EQ(r.damaged_total, 1u << 20);
	EXPECT_GE(calls, 16);
}
