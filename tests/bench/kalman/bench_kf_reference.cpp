// Benchmark: N steps of the double reference, the full 9-state form
// (KfReference) or, with "block" as the second argument, the 3x3 block form.
#include "bench_common.h"
#include "kf_reference.hpp"

#include <cstring>

int main(int argc, char **argv)
{
	const bool block = argc == 3 && std::strcmp(argv[2], "block") == 0;
	const long n = kf_bench_n(block ? 2 : argc, argv);
	static int32_t in[KF_BENCH_BUF][3];
	kf_bench_input(in);
	std::vector<Eigen::Vector3d> z(KF_BENCH_BUF);
	for (int i = 0; i < KF_BENCH_BUF; i++)
		for (int k = 0; k < 3; k++)
			z[i](k) = in[i][k] * 9.80665e-6;
	const double dt = 1.0 / 200.0;
	const auto cfg = mpcal::kf::datasheet_config(dt);
	double sink = 0;
	if (block) {
		mpcal::kf::KfAxisReference kf(cfg, dt);
		for (long i = 0; i < n; i++) {
			kf.step(z[i % KF_BENCH_BUF]);
			sink += kf.x()(0, 2);
		}
	} else {
		mpcal::kf::KfReference kf(cfg, dt);
		for (long i = 0; i < n; i++) {
			kf.step(z[i % KF_BENCH_BUF]);
			sink += kf.pos()(2);
		}
	}
	std::printf("%ld steps (%s), pos %g\n", n, block ? "3x3 block" : "9-state", sink);
	return 0;
}
