// The calibration file's JSON, read as the calibration grammar says
// (common/formats/README.md, "Calibration file"; the limits in
// mpcal/calib_grammar.h, which adisd's reader uses too): RFC 8259 JSON without a
// byte-order mark, NUL byte, invalid UTF-8, lone surrogate escape, duplicate key or
// escape sequence in a key, nested at most 16 deep, at most 1024 values and keys,
// numbers of at most 63 characters that fit a double, shorter than 256 KiB. The
// fields are checked by Calibration::from_json.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

namespace mpcal
{

// The document, or InputError "NAME: not a valid mpcal calibration file: line L,
// column C: why". Never throws anything else but std::bad_alloc.
nlohmann::ordered_json parse_calibration_json(std::string_view text, const std::string &name);

} // namespace mpcal
