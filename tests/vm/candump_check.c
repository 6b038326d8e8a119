/* candump_check: decodes a candump -l log of adisd's stream on the host (with
 * the project's CAN decoder) and checks what the VM tests claim about it.
 *
 * Marker frames (id --marker, default 0x7FF, sent by the in-VM script with
 * cansend around a fault) split the log into segments; samples are counted
 * per segment in the order the decoder emits them, so "streaming resumed
 * after the fault" is a count in the last segment.
 *
 * usage: candump_check LOG [--node N] [--marker ID] [--max-gaps N]
 *                          [--min-samples N] [--min-segment K:N] [--max-missing N]
 *                          [--min-health COUNTER:N] [--text OUT]
 * --text writes the decoded samples as a text session for mpcal
 * (columns t,ax,ay,az,gx,gy,gz: seconds, g, deg/s), with a header line.
 * COUNTER is one of the HEALTH frame's counters as last logged (missed,
 * spi_errors, can_drops, recoveries, drdy_timeouts), so a fault test can
 * check that adisd counted the fault and told the bus. Prints key=value lines; exit 0 when every
 * given bound holds, 1 otherwise, 2 on a bad log or usage.
 */
#include <errno.h>
#include <inttypes.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mpcal/can_layout.h"
#include "mpcal/candump.h"

#define MAX_SEGMENTS 16

static struct mpcal_can_decoder dec;

struct seg_count {
	uint64_t samples, gap_flagged, recovered;
};

static FILE *text_out;
static uint64_t text_t0;
static bool text_have_t0;

static void write_text(const struct mpcal_sample *s)
{
	if (!text_out || !(s->present & MPCAL_P_ACCEL) || !(s->present & MPCAL_P_GYRO) ||
	    (s->flags & MPCAL_SF_NO_TIME))
		return;
	if (!text_have_t0) {
		text_t0 = s->t_ns;
		text_have_t0 = true;
	}
	fprintf(text_out, "%.6f %.6f %.6f %.6f %.6f %.6f %.6f\n",
	        (double)(s->t_ns - text_t0) * 1e-9, s->accel[0] * 1e-6, s->accel[1] * 1e-6,
	        s->accel[2] * 1e-6, s->gyro[0] * 1e-6, s->gyro[1] * 1e-6, s->gyro[2] * 1e-6);
}

static void drain(struct seg_count *seg, uint64_t *first_seq_gap)
{
	struct mpcal_sample s;
	uint32_t missing;
	while (mpcal_can_decoder_pop(&dec, &s, &missing) == 1) {
		write_text(&s);
		seg->samples++;
		if (s.flags & MPCAL_SF_GAP)
			seg->gap_flagged++;
		if (s.flags & MPCAL_SF_RECOVERED)
			seg->recovered++;
		if (missing && *first_seq_gap == UINT64_MAX)
			*first_seq_gap = s.seq;
	}
}

int main(int argc, char **argv)
{
	if (argc < 2) {
		fprintf(stderr, "usage: candump_check LOG [--node N] [--marker ID] [--max-gaps N] "
		                "[--min-samples N] [--min-segment K:N] [--max-missing N]\n");
		return 2;
	}
	const char *path = argv[1];
	unsigned node = MPCAL_CAN_NODE_DEFAULT;
	uint32_t marker = 0x7FF;
	long long max_gaps = -1, min_samples = -1, max_missing = -1;
	int min_seg_k[MAX_SEGMENTS];
	long long min_seg_n[MAX_SEGMENTS];
	int n_min_seg = 0;
	const char *min_h_name[MAX_SEGMENTS];
	long long min_h_n[MAX_SEGMENTS];
	int n_min_h = 0;
	for (int i = 2; i < argc; i++) {
		if (i + 1 >= argc) {
			fprintf(stderr, "candump_check: %s needs a value\n", argv[i]);
			return 2;
		}
		const char *a = argv[i], *v = argv[++i];
		if (!strcmp(a, "--node"))
			node = (unsigned)strtoul(v, NULL, 0);
		else if (!strcmp(a, "--marker"))
			marker = (uint32_t)strtoul(v, NULL, 0);
		else if (!strcmp(a, "--text")) {
			text_out = fopen(v, "w");
			if (!text_out) {
				fprintf(stderr, "candump_check: cannot write %s: %s\n", v,
				        strerror(errno));
				return 2;
			}
			fprintf(text_out, "t ax ay az gx gy gz\n");
		} else if (!strcmp(a, "--max-gaps"))
			max_gaps = strtoll(v, NULL, 0);
		else if (!strcmp(a, "--max-missing"))
			max_missing = strtoll(v, NULL, 0);
		else if (!strcmp(a, "--min-samples"))
			min_samples = strtoll(v, NULL, 0);
		else if (!strcmp(a, "--min-segment") && n_min_seg < MAX_SEGMENTS) {
			char *colon = strchr(v, ':');
			if (!colon) {
				fprintf(stderr, "candump_check: --min-segment takes K:N\n");
				return 2;
			}
			min_seg_k[n_min_seg] = atoi(v);
			min_seg_n[n_min_seg++] = strtoll(colon + 1, NULL, 0);
		} else if (!strcmp(a, "--min-health") && n_min_h < MAX_SEGMENTS) {
			char *colon = strchr(v, ':');
			if (!colon) {
				fprintf(stderr, "candump_check: --min-health takes COUNTER:N\n");
				return 2;
			}
			*colon = '\0';
			min_h_name[n_min_h] = v;
			min_h_n[n_min_h++] = strtoll(colon + 1, NULL, 0);
		} else {
			fprintf(stderr, "candump_check: unknown option %s\n", a);
			return 2;
		}
	}
	FILE *fp = fopen(path, "r");
	if (!fp) {
		fprintf(stderr, "candump_check: cannot open %s: %s\n", path, strerror(errno));
		return 2;
	}
	struct mpcal_can_config cfg;
	mpcal_can_config_default(&cfg);
	cfg.node_id = (uint8_t)node;
	mpcal_can_decoder_init(&dec, &cfg, 0);
	struct mpcal_candump_reader rd;
	mpcal_candump_reader_init(&rd, fp);
	struct mpcal_candump_record rec;
	struct mpcal_candump_error err;
	struct seg_count seg[MAX_SEGMENTS];
	memset(seg, 0, sizeof seg);
	int cur = 0, rc;
	uint64_t lines = 0, markers = 0, first_gap = UINT64_MAX;
	while ((rc = mpcal_candump_read(&rd, &rec, &err)) != 0) {
		if (rc < 0) {
			fprintf(stderr, "candump_check: %s:%lu: %s\n", path, err.line, err.reason);
			fclose(fp);
			return 2;
		}
		lines++;
		if (rec.frame.id == marker && !(rec.frame.flags & MPCAL_CANF_EFF)) {
			/* Everything the decoder has so far belongs before the marker. */
			drain(&seg[cur], &first_gap);
			markers++;
			if (cur + 1 < MAX_SEGMENTS)
				cur++;
			continue;
		}
		mpcal_can_decoder_push(&dec, &rec.frame);
		drain(&seg[cur], &first_gap);
	}
	fclose(fp);
	mpcal_can_decoder_flush(&dec);
	drain(&seg[cur], &first_gap);
	if (text_out && fclose(text_out) != 0) {
		fprintf(stderr, "candump_check: writing the text session failed\n");
		return 2;
	}

	const struct mpcal_can_decoder_stats *st = &dec.stats;
	uint64_t total = 0;
	printf("log=%s\nlines=%" PRIu64 " markers=%" PRIu64 "\n", path, lines, markers);
	printf("frames=%" PRIu64 " foreign=%" PRIu64 " malformed=%" PRIu64 " duplicates=%" PRIu64
	       " late=%" PRIu64 "\n",
	       st->frames, st->foreign, st->malformed, st->duplicates, st->late);
	printf("samples=%" PRIu64 " gaps=%" PRIu64 " missing=%" PRIu64 " incomplete=%" PRIu64
	       " timerefs=%" PRIu64 " resyncs=%" PRIu64 " no_time=%" PRIu64 "\n",
	       st->samples, st->gaps, st->missing, st->incomplete, st->timerefs, st->resyncs,
	       st->no_time);
	if (first_gap != UINT64_MAX)
		printf("first_gap_before_seq=%" PRIu64 "\n", first_gap);
	for (int k = 0; k <= cur; k++) {
		printf("segment%d_samples=%" PRIu64 " segment%d_gap_flagged=%" PRIu64
		       " segment%d_recovered=%" PRIu64 "\n",
		       k, seg[k].samples, k, seg[k].gap_flagged, k, seg[k].recovered);
		total += seg[k].samples;
	}
	printf("health: missed=%" PRIu32 " spi_errors=%" PRIu32 " can_drops=%" PRIu32
	       " recoveries=%" PRIu32 " drdy_timeouts=%" PRIu32 "\n",
	       dec.health.missed_samples, dec.health.spi_errors, dec.health.can_drops,
	       dec.health.recoveries, dec.health.drdy_timeouts);

	int bad = 0;
	if (max_gaps >= 0 && st->gaps > (uint64_t)max_gaps) {
		printf("FAIL gaps %" PRIu64 " > %lld\n", st->gaps, max_gaps);
		bad = 1;
	}
	if (max_missing >= 0 && st->missing > (uint64_t)max_missing) {
		printf("FAIL missing %" PRIu64 " > %lld\n", st->missing, max_missing);
		bad = 1;
	}
	if (min_samples >= 0 && total < (uint64_t)min_samples) {
		printf("FAIL samples %" PRIu64 " < %lld\n", total, min_samples);
		bad = 1;
	}
	for (int i = 0; i < n_min_seg; i++) {
		int k = min_seg_k[i];
		uint64_t have = k >= 0 && k <= cur ? seg[k].samples : 0;
		if (have < (uint64_t)min_seg_n[i]) {
			printf("FAIL segment %d has %" PRIu64 " samples < %lld\n", k, have,
			       min_seg_n[i]);
			bad = 1;
		}
	}
	for (int i = 0; i < n_min_h; i++) {
		const struct mpcal_can_health *h = &dec.health;
		const char *n = min_h_name[i];
		long long have;
		if (!strcmp(n, "missed"))
			have = h->missed_samples;
		else if (!strcmp(n, "spi_errors"))
			have = h->spi_errors;
		else if (!strcmp(n, "can_drops"))
			have = h->can_drops;
		else if (!strcmp(n, "recoveries"))
			have = h->recoveries;
		else if (!strcmp(n, "drdy_timeouts"))
			have = h->drdy_timeouts;
		else {
			fprintf(stderr, "candump_check: unknown health counter %s\n", n);
			return 2;
		}
		if (have < min_h_n[i]) {
			printf("FAIL health %s %lld < %lld\n", n, have, min_h_n[i]);
			bad = 1;
		}
	}
	printf("candump_check: %s\n", bad ? "FAILED" : "ok");
	return bad;
}
