// Writes a synthetic session with known truth as text, for benchmarks and manual
// runs: make_session OUT.csv [minutes] [--accel-only] [--plate]
#include "synth.hpp"

#include <cstdlib>
#include <cstring>

int main(int argc, char **argv)
{
	if (argc < 2) {
		std::fprintf(stderr,
		             "usage: %s OUT.csv [minutes] [--accel-only] [--plate] [--six]\n",
		             argv[0]);
		return 64;
	}
	synth::SessionSpec sp;
	sp.fs = 200.0;
	sp.accel_sigma = ADIS_ACCEL_NOISE_DENSITY_G_RTHZ * std::sqrt(sp.fs / 2.0);
	sp.gyro_sigma = ADIS_GYRO_NOISE_DENSITY_DPS_RTHZ * std::sqrt(sp.fs / 2.0);
	double minutes = argc > 2 && argv[2][0] != '-' ? std::atof(argv[2]) : 0.0;
	for (int i = 2; i < argc; ++i) {
		if (!std::strcmp(argv[i], "--accel-only"))
			sp.with_gyro = false;
		if (!std::strcmp(argv[i], "--six"))
			sp.dirs = synth::six_faces(0.01);
		if (!std::strcmp(argv[i], "--plate")) {
			for (const auto &d : synth::six_faces(0.0)) {
				sp.plate.push_back({d, 60.0});
				sp.plate.push_back({d, -60.0});
			}
		}
	}
	if (minutes > 0) {
		// Stretch the dwell so the session lasts the requested time.
		const double fixed = sp.rest_s + (sp.dirs.size() - 1) * sp.move_s;
		sp.dwell_s = (minutes * 60.0 - fixed) / sp.dirs.size();
	}
	const mpcal::Series s = synth::make_session(sp);
	synth::write_text(argv[1], s);
	std::fprintf(stderr, "%zu samples\n", s.size());
	return 0;
}
