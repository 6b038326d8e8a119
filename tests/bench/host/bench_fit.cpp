// Benchmark (not a test): the fit alone on the 39 pose means of the paper's
// geometry. Prints the median over many runs of the bare Levenberg-Marquardt
// solve and of the full fit (observability, outliers, next pose, jackknife).
#include "core/fit.hpp"
#include "synth.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>

int main(int argc, char **argv)
{
	const int runs = argc > 1 ? std::atoi(argv[1]) : 1001;
	std::mt19937_64 rng(1);
	const auto obs = synth::pose_means(synth::table1(), synth::paper39(), 1.0, 6e-4, &rng);
	mpcal::FitOptions o;
	auto median = [&](auto &&f) {
		std::vector<double> t;
		for (int i = 0; i < runs; ++i) {
			const auto a = std::chrono::steady_clock::now();
			f();
			t.push_back(std::chrono::duration<double, std::micro>(
			                std::chrono::steady_clock::now() - a)
			                .count());
		}
		std::nth_element(t.begin(), t.begin() + runs / 2, t.end());
		return t[static_cast<size_t>(runs / 2)];
	};
	int it = 0;
	const double solve = median(
	    [&] { it = mpcal::solve_norm_model(obs, o, mpcal::Vec9::Zero(), true).iterations; });
	const double full = median([&] { mpcal::fit_norm_model(obs, o); });
	std::printf("39 pose means: LM solve %.1f us (%d iterations), full fit with jackknife %.1f "
	            "us (median of %d)\n",
	            solve, it, full, runs);
	return 0;
}
