/* Benchmark: N updates of the fixed-point filter (three axes, shared
 * covariance). Run under callgrind; see firmware/kalman/README.md. With a
 * second argument "steady" the filter is first run to the fixed point of its
 * covariance recursion, so the N updates reuse the covariance step. */
#include <string.h>

#include "bench_common.h"
#include "mpcal/kf_fixed.h"

int main(int argc, char **argv)
{
	const long n = kf_bench_n(argc, argv);
	static int32_t in[KF_BENCH_BUF][3];
	kf_bench_input(in);
	struct kf_design d;
	kf_design_default(&d, 1.0 / 200.0);
	struct kf_params p;
	struct kf_fixed kf;
	if (kf_params_from_design(&p, &d) || kf_fixed_init(&kf, &p)) {
		fprintf(stderr, "bench_kf_fixed: bad parameters\n");
		return 1;
	}
	struct kf_fixed_out out;
	int64_t sink = 0;
	if (argc > 2 && !strcmp(argv[2], "steady")) {
		for (long i = 0; i < 2000000 && !kf.steady; i++)
			kf_fixed_update(&kf, in[i % KF_BENCH_BUF], NULL);
		if (!kf.steady) {
			fprintf(stderr, "bench_kf_fixed: no fixed point reached\n");
			return 1;
		}
	}
	for (long i = 0; i < n; i++) {
		kf_fixed_update(&kf, in[i % KF_BENCH_BUF], &out);
		sink += out.pos[2];
	}
	printf("%ld updates, flags %u, pos %lld\n", n, out.flags, (long long)sink);
	return 0;
}
