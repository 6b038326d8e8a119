// Checks a calibration file a program wrote against the calibration grammar: the
// schema and the rules it cannot state (tests/formats/check_calibration_schema.py).
#pragma once

#include "run_command.hpp"

#include <string>

namespace testcmd
{

// code 0 when the file conforms; out says why not.
inline Result check_calibration_schema(const std::string &path)
{
	const std::string src = MPCAL_SOURCE_DIR;
	return run("python3 '" + src + "/tests/formats/check_calibration_schema.py' '" + src +
	           "/common/formats/calibration.schema.json' --valid '" + path + "'");
}

} // namespace testcmd
