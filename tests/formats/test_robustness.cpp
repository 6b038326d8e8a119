// Hostile input: mutated candump lines, random frames into the reassembler,
// damaged recordings. Nothing may crash or read out of bounds (the ASan/UBSan
// build runs these too), every rejection carries a reason, and the
// reassembler's output stays in strictly increasing sequence order.
#include <gtest/gtest.h>

#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "mpcal/can_layout.h"
#include "mpcal/candump.h"
#include "mpcal/recording.h"
#include "util.hpp"

using fmt_test::Lcg;

TEST(Robustness, MutatedCandumpLines)
{
	const char *seeds[] = {
	    "(1700000000.000123) can0 181#0102030405060708",
	    "(0000000004.000040) can0 141##1F0F1F2F3F4F5F6F7F8F9FAFB",
	    "(0000000001.000005) can0 12345678#DEAD R",
	    "(0000000002.000000) can0 123#R4",
	    "(1700000000.123456789) vcan0 1ab#de.ad.be.ef",
	};
	const char alphabet[] = "0123456789ABCDEFabcdefRrTX#._() \t\n";
	Lcg rng(99);
	int accepted = 0, rejected = 0, ignored = 0;
	for (int it = 0; it < 20000; it++) {
		std::string line = seeds[rng.next() % 5];
		int edits = 1 + static_cast<int>(rng.next() % 4);
		for (int e = 0; e < edits; e++) {
			size_t pos = line.empty() ? 0 : rng.next() % line.size();
			char c = alphabet[rng.next() % (sizeof(alphabet) - 1)];
			switch (rng.next() % 3) {
			case 0:
				if (!line.empty())
					line[pos] = c;
				break;
			case 1:
				line.insert(line.begin() + static_cast<long>(pos), c);
				break;
			default:
				if (!line.empty())
					line.erase(pos, 1 + rng.next() % 3);
				break;
			}
		}
		// Exact-size heap copy without a NUL, so ASan sees any over-read.
		std::unique_ptr<char[]> buf(new char[line.size() + 1]);
		std::memcpy(buf.get(), line.data(), line.size());
		mpcal_candump_record r;
		mpcal_candump_error err;
		int rc = mpcal_candump_parse_line(buf.get(), line.size(), &r, &err);
		ASSERT_TRUE(rc == -1 || rc == 0 || rc == 1) << line;
		if (rc == 1) {
			accepted++;
			const bool fd = r.frame.flags & MPCAL_CANF_FD;
			ASSERT_LE(r.frame.len, fd ? 64 : 8) << line;
			ASSERT_LT(r.usec, 1000000u) << line;
			// What was accepted formats back to a line that parses the same.
			char out[MPCAL_CANDUMP_LINE_MAX];
			int n = mpcal_candump_format(out, sizeof(out), r.sec, r.usec, r.iface,
			                             &r.frame);
			ASSERT_GT(n, 0) << line << " -> iface \"" << r.iface << "\" id " << std::hex
			                << r.frame.id << " len " << std::dec << int(r.frame.len)
			                << " flags " << int(r.frame.flags);
			mpcal_candump_record r2;
			ASSERT_EQ(mpcal_candump_parse_line(out, static_cast<size_t>(n), &r2, &err),
			          1)
			    << out;
			EXPECT_EQ(r2.frame.id, r.frame.id);
			EXPECT_EQ(r2.frame.len, r.frame.len);
			EXPECT_EQ(r2.frame.flags, r.frame.flags);
			EXPECT_EQ(0, std::memcmp(r2.frame.data, r.frame.data, r.frame.len));
		} else if (rc == -1) {
			rejected++;
			ASSERT_GT(std::strlen(err.reason), 0u) << line;
			ASSERT_LE(err.column, line.size()) << line;
		} else {
			ignored++;
		}
	}
	// The mutations must exercise all three outcomes.
	EXPECT_GT(accepted, 1000);
	EXPECT_GT(rejected, 1000);
	EXPECT_GT(ignored, 100);
}

TEST(Robustness, RandomFramesIntoTheReassembler)
{
	// A real stream with random damage: dropped, duplicated, swapped and
	// corrupted frames, plus foreign traffic.
	mpcal_can_config cfg;
	mpcal_can_config_default(&cfg);
	cfg.send_kf = true;
	Lcg rng(7);
	auto d = std::make_unique<mpcal_can_decoder>();
	mpcal_can_decoder_init(d.get(), &cfg, 0);
	std::vector<mpcal_can_frame> frames;
	for (uint32_t k = 0; k < 20000; k++) {
		mpcal_sample s =
		    fmt_test::native_sample(0xFFFF0000u + k, 1000000000ull + 5000000ull * k, rng);
		s.flags |= MPCAL_SF_RESAMPLED;
		s.present |= MPCAL_P_KF_ALL;
		mpcal_can_frame f[MPCAL_CAN_MAX_FRAMES_PER_SAMPLE];
		size_t n = mpcal_can_pack_sample(&s, &cfg, f, MPCAL_CAN_MAX_FRAMES_PER_SAMPLE);
		frames.insert(frames.end(), f, f + n);
	}
	uint64_t emitted = 0;
	bool have_last = false;
	uint32_t last = 0;
	auto drain = [&]() {
		mpcal_sample o;
		uint32_t gap;
		while (mpcal_can_decoder_pop(d.get(), &o, &gap) == 1) {
			if (have_last && !(o.flags & MPCAL_SF_NO_TIME)) {
				int32_t step = static_cast<int32_t>(o.seq - last);
				ASSERT_GT(step, 0) << "sequence order";
				if (!(o.flags & MPCAL_SF_CAN_GAP))
					ASSERT_EQ(step, 1);
				else
					ASSERT_EQ(static_cast<uint32_t>(step), gap + 1);
			}
			have_last = true;
			last = o.seq;
			emitted++;
		}
	};
	for (size_t i = 0; i < frames.size(); i++) {
		mpcal_can_frame f = frames[i];
		uint32_t r = rng.next() % 1000;
		if (r < 20)
			continue; // dropped
		if (r < 30 && i + 1 < frames.size())
			std::swap(f, frames[i + 1]);
		if (r >= 30 && r < 35)
			f.data[rng.next() % 8] ^=
			    static_cast<uint8_t>(1u << (rng.next() % 8));     // corrupted
		if ((f.id == 0x481 || f.id == 0x4C1) && rng.next() % 20 == 0) // bad reference
			f.data[rng.next() % 8] ^= static_cast<uint8_t>(1u << (rng.next() % 8));
		if (r >= 35 && r < 40)
			f.len = static_cast<uint8_t>(rng.next() % 9); // wrong length
		mpcal_can_decoder_push(d.get(), &f);
		if (r >= 40 && r < 50)
			mpcal_can_decoder_push(d.get(), &f); // duplicated
		if (r >= 50 && r < 60) {
			mpcal_can_frame junk;
			std::memset(&junk, 0, sizeof(junk));
			junk.id = rng.next() & 0x7FF;
			junk.len = static_cast<uint8_t>(rng.next() % 9);
			for (int b = 0; b < 8; b++)
				junk.data[b] = static_cast<uint8_t>(rng.next());
			mpcal_can_decoder_push(d.get(), &junk);
		}
		drain();
	}
	mpcal_can_decoder_flush(d.get());
	drain();
	// Corrupted counters can make phantom samples or gaps; most samples
	// still come through.
	EXPECT_GT(emitted, 19000u);
	EXPECT_GT(d->stats.malformed, 0u);
	EXPECT_GT(d->stats.foreign, 0u);
	EXPECT_EQ(d->stats.overflow, 0u);
}

TEST(Robustness, DamagedRecordings)
{
	// Every single-byte change in the header or a record is detected.
	std::vector<uint8_t> buf(MPCAL_REC_HEADER_SIZE + 3 * MPCAL_REC_RECORD_SIZE);
	mpcal_rec_writer w;
	ASSERT_EQ(mpcal_rec_writer_init(&w, buf.data(), buf.size(), nullptr, nullptr), 0);
	mpcal_rec_header h;
	std::memset(&h, 0, sizeof(h));
	h.gyro_range_dps = 300;
	h.output_rate_uhz = 200000000u;
	std::strcpy(h.firmware_version, "adisd test");
	ASSERT_EQ(mpcal_rec_writer_header(&w, &h), 0);
	Lcg rng(5);
	for (uint32_t k = 0; k < 3; k++) {
		mpcal_sample s = fmt_test::native_sample(k, k, rng);
		ASSERT_EQ(mpcal_rec_writer_sample(&w, &s), 0);
	}
	ASSERT_EQ(w.used, buf.size());
	struct Src {
		const std::vector<uint8_t> *b;
		size_t pos;
		static long read(void *ctx, void *out, size_t len)
		{
			auto *s = static_cast<Src *>(ctx);
			size_t n = std::min(len, s->b->size() - s->pos);
			if (n)
				std::memcpy(out, s->b->data() + s->pos, n);
			s->pos += n;
			return static_cast<long>(n);
		}
	};
	for (size_t pos = 0; pos < buf.size(); pos++) {
		std::vector<uint8_t> bad = buf;
		bad[pos] ^= static_cast<uint8_t>(1u << (pos % 8));
		Src src{&bad, 0};
		mpcal_rec_reader r;
		int rc = mpcal_rec_reader_open(&r, Src::read, &src);
		if (rc == 0) {
			mpcal_rec_item it;
			int n = 0;
			while ((rc = mpcal_rec_read(&r, &it)) == 1)
				n++;
			ASSERT_LT(rc, 0) << "undetected change at byte " << pos;
			ASSERT_LT(n, 3);
		}
		ASSERT_NE(r.message[0], '\0') << pos;
	}
}
