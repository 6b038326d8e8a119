// Error kinds of mpcal and the process exit codes they map to (sysexits.h where
// one fits). A caller scripting mpcal needs to tell "your file is wrong" from
// "the data are fine but the fit cannot be trusted".
#pragma once

#include <stdexcept>
#include <string>

namespace mpcal
{

enum ExitCode : int {
	kExitOk = 0,
	kExitUntrusted = 3,    // fit ran but is not trustworthy (observability, no convergence)
	kExitUsage = 64,       // EX_USAGE: bad command line
	kExitDataErr = 65,     // EX_DATAERR: input malformed or physically implausible
	kExitNoInput = 66,     // EX_NOINPUT: input file missing or unreadable
	kExitUnavailable = 69, // EX_UNAVAILABLE: e.g. no SocketCAN on this machine
	kExitSoftware = 70,    // EX_SOFTWARE: internal error (a bug)
	kExitCantCreate = 73,  // EX_CANTCREAT: output file cannot be written
	kExitIoErr = 74,       // EX_IOERR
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
