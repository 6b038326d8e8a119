// Error kinds of mpcal and the process exit codes they map to (sysexits.h where
// one fits). A caller scripting mpcal needs to tell "your file is wrong" from
// "the data are fine but the fit cannot be trusted".
#pragma once

#include <stdexcept>
#include <string>

#include "mpcal/exit_codes.h"

namespace mpcal
{

enum ExitCode : int {
	kExitOk = MPCAL_EXIT_OK,
	kExitUntrusted = 3, // fit ran but is not trustworthy (observability, no convergence)
	kExitUsage = MPCAL_EXIT_USAGE,
	kExitDataErr = MPCAL_EXIT_DATAERR,         // input malformed or physically implausible
	kExitNoInput = MPCAL_EXIT_NOINPUT,         // input file missing or unreadable
	kExitUnavailable = MPCAL_EXIT_UNAVAILABLE, // e.g. no SocketCAN on this machine
	kExitSoftware = MPCAL_EXIT_SOFTWARE,       // internal error (a bug)
	kExitCantCreate = MPCAL_EXIT_CANTCREAT,    // output file cannot be written
	kExitIoErr = MPCAL_EXIT_IOERR,
};

class Error : public std::runtime_error
{
      public:
	Error(ExitCode code, const std::string &msg) : std::runtime_error(msg), code_(code)
	{
	}
	ExitCode code() const
	{
		return code_;
	}

      private:
	ExitCode code_;
};

// Malformed or implausible input data.
struct InputError : Error {
	explicit InputError(const std::string &m) : Error(kExitDataErr, m)
	{
	}
};
// The problem is not determined well enough by the data (rank, conditioning, convergence).
struct FitError : Error {
	explicit FitError(const std::string &m) : Error(kExitUntrusted, m)
	{
	}
};
struct UsageError : Error {
	explicit UsageError(const std::string &m) : Error(kExitUsage, m)
	{
	}
};

} // namespace mpcal
