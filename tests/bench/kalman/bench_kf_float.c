/* Benchmark: N updates of the float32 twin of the fixed-point filter. */
#include "bench_common.h"
#include "mpcal/kf_float.h"

int main(int argc, char **argv)
{
	const long n = kf_bench_n(argc, argv);
	static int32_t in[KF_BENCH_BUF][3];
	static float inf[KF_BENCH_BUF][3];
	kf_bench_input(in);
	for (int i = 0; i < KF_BENCH_BUF; i++)
		for (int k = 0; k < 3; k++)
			inf[i][k] = (float)in[i][k];
	struct kf_design d;
	kf_design_default(&d, 1.0 / 200.0);
	struct kf_float kf;
	if (kf_float_init(&kf, &d)) {
		fprintf(stderr, "bench_kf_float: bad parameters\n");
		return 1;
	}
	struct kf_float_out out;
	double sink = 0;
	for (long i = 0; i < n; i++) {
		kf_float_update(&kf, inf[i % KF_BENCH_BUF], &out);
		sink += (double)out.pos[2];
	}
	printf("%ld updates, pos %g\n", n, sink);
	return 0;
}
