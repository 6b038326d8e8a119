// The text reader alone (core/text_input.cpp): a session file read and parsed RUNS
// times into a sink that only sums the samples, the median time per line and per run
// printed. On this thread, what the fit's reader thread costs without the detector or
// the process start; with --piped, the same through the fit's hand-over to a second
// thread (core/sample_pipe.hpp), which the summing sink there leaves as the
// hand-over's own cost.
// usage: mpcal_bench_read_text FILE [RUNS] [COLUMNS] [--piped]
#include "core/sample_pipe.hpp"
#include "core/text_input.hpp"
#include "core/units.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace
{

class SummingSink : public mpcal::SampleSink
{
      public:
	void add(const mpcal::SessionSample &x) override
	{
		sum += x.t + x.acc.sum();
		++n;
	}
	double sum = 0;
	size_t n = 0;
};

} // namespace

int main(int argc, char **argv)
{
	const bool piped = argc > 1 && std::strcmp(argv[argc - 1], "--piped") == 0;
	argc -= piped;
	if (argc < 2) {
		std::fprintf(stderr, "usage: %s FILE [RUNS] [COLUMNS] [--piped]\n", argv[0]);
		return 64;
	}
	const int runs = argc > 2 ? std::atoi(argv[2]) : 21;
	mpcal::TextInputOptions topt;
	if (argc > 3 && std::strcmp(argv[3], "-") != 0)
		topt.columns = argv[3];
	const mpcal::ResolvedUnits units = mpcal::resolve_units(mpcal::UnitOptions{});
	std::vector<double> ms;
	double check = 0;
	size_t lines = 0;
	for (int r = 0; r < runs; ++r) {
		mpcal::Series meta;
		SummingSink sink;
		const auto t0 = std::chrono::steady_clock::now();
		const mpcal::SessionReader read = [&](mpcal::Series &m, mpcal::SampleSink &k) {
			mpcal::stream_text(argv[1], topt, units, m, k);
		};
		if (piped)
			mpcal::stream_piped(read, meta, sink);
		else
			read(meta, sink);
		const auto t1 = std::chrono::steady_clock::now();
		ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
		check = sink.sum;
		lines = sink.n;
	}
	std::sort(ms.begin(), ms.end());
	const double median = ms[ms.size() / 2];
	std::printf("%s%zu samples, %d runs: median %.3f ms (%.1f ns a line), fastest %.3f ms; "
	            "checksum %.17g\n",
	            piped ? "piped: " : "", lines, runs, median,
	            median * 1e6 / static_cast<double>(lines), ms.front(), check);
	return 0;
}
