// One entry point for every session format: text/CSV, adisd native recordings and
// candump logs of adisd's CAN stream (classic and FD).
#pragma once

#include "core/series.hpp"
#include "core/text_input.hpp"
#include "core/units.hpp"

#include <string>

namespace mpcal
{

enum class InputFormat { Auto, Text, Candump, Recording };

struct InputOptions {
	InputFormat format = InputFormat::Auto;
	TextInputOptions text;
	UnitOptions units;
	unsigned can_node = 1; // adisd node id in a CAN log
	// Recordings/CAN logs: keep values adisd calibrated (mpcal check of adisd's output)
	// instead of going back to the nominal raw words.
	bool keep_calibrated = false;
	// Recordings/CAN logs: refuse the file at its first damage (a torn or cut line, a
	// record whose checksum fails) and at a sample a lost frame left incomplete,
	// instead of skipping them and counting what was lost (Series::damaged,
	// lost_samples).
	bool strict = false;
};

InputFormat parse_format(const std::string &s); // auto|text|candump|recording; UsageError

// Sniffs the first bytes: "MPCALREC" magic, a candump line "(sec.usec) iface id#...",
// otherwise text. Throws UsageError for a pipe or other non-regular file, whose start
// sniffing would consume: those need an explicit format.
InputFormat sniff_format(const std::string &path);

Series read_input(const std::string &path, const InputOptions &o);

// Provided by input_formats.cpp (the formats library).
Series read_recording(const std::string &path, const InputOptions &o);
Series read_candump(const std::string &path, const InputOptions &o);

} // namespace mpcal
