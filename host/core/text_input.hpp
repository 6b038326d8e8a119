// Plain text / CSV sessions with declared columns (--columns t,ax,ay,az[,gx,gy,gz][,temp]).
#pragma once

#include "core/series.hpp"
#include "core/units.hpp"

#include <string>
#include <vector>

namespace mpcal
{

enum class Column { T, AX, AY, AZ, GX, GY, GZ, TEMP, SKIP };

struct ColumnLayout {
	std::vector<Column> cols;
	int idx[8] = {-1, -1, -1, -1, -1, -1, -1, -1}; // field index of each Column, -1 if absent
	bool has(Column c) const
	{
		return idx[static_cast<int>(c)] >= 0;
	}
};

// Parses "t,ax,ay,az,gx,gy,gz,temp" ('_' or 'skip' ignores a field). Throws UsageError.
ColumnLayout parse_columns(const std::string &spec);

struct TextInputOptions {
	std::string columns;     // empty: take them from a header line, else t,ax,ay,az
	double rate_hz = 0.0;    // --rate; required when there is no time column
	double time_scale = 1.0; // seconds per time-column unit (--time-unit)
	bool skip_bad_lines = false;
};

// Reads a whole text session (host/README.md, Input) from a file or a pipe.
// Throws InputError with the line number for malformed content, Error(kExitNoInput)
// when the file cannot be opened.
Series read_text(const std::string &path, const TextInputOptions &topt, const ResolvedUnits &units);

// Parses the same format from memory (tests).
Series parse_text(const char *data, size_t len, const std::string &name,
                  const TextInputOptions &topt, const ResolvedUnits &units);

} // namespace mpcal
