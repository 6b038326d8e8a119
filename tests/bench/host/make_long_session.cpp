// Writes a calibration session of any length in any of mpcal's input formats
// (tests/host/long_session.hpp), for the memory and time benchmarks of long inputs:
//   mpcal_make_long_session text|candump|recording OUT HOURS
#include "long_session.hpp"

#include <cstdio>
#include <cstdlib>
#include <string>

int main(int argc, char **argv)
{
	if (argc != 4) {
		std::fprintf(stderr, "usage: %s text|candump|recording OUT HOURS\n", argv[0]);
		return 64;
	}
	const std::string fmt = argv[1];
	const double hours = std::atof(argv[3]);
	if ((fmt != "text" && fmt != "candump" && fmt != "recording") || !(hours > 0)) {
		std::fprintf(stderr, "usage: %s text|candump|recording OUT HOURS\n", argv[0]);
		return 64;
	}
	FILE *f = std::fopen(argv[2], "wb");
	if (!f) {
		std::perror(argv[2]);
		return 73;
	}
	static char iobuf[1 << 20];
	std::setvbuf(f, iobuf, _IOFBF, sizeof iobuf);
	const uint64_t n = long_session::write(fmt, f, hours);
	if (std::fclose(f) != 0) {
		std::perror(argv[2]);
		return 74;
	}
	std::fprintf(stderr, "%llu samples\n", static_cast<unsigned long long>(n));
	return 0;
}
