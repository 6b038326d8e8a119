// Linked when the formats library is not part of the build.
#include "core/errors.hpp"
#include "core/input.hpp"

namespace mpcal
{

bool have_binary_formats()
{
	return false;
}
Series read_recording(const std::string &path, const InputOptions &)
{
	throw Error(kExitUnavailable, path + ": recordings need the formats library");
}
Series read_candump(const std::string &path, const InputOptions &)
{
	throw Error(kExitUnavailable, path + ": candump logs need the formats library");
}

} // namespace mpcal
