// Runs a shell command for the command-line tests: its exit status (-1 if it did not
// exit) and everything it wrote to stdout and stderr.
#pragma once

#include <cstdio>
#include <string>
#include <sys/wait.h>

namespace testcmd
{

struct Result {
	int code;
	std::string out;
};

inline Result run(const std::string &cmd)
{
	FILE *p = popen((cmd + " 2>&1").c_str(), "r");
	Result r{-1, {}};
	if (!p)
		return r;
	char b[4096];
	size_t n;
	while ((n = std::fread(b, 1, sizeof b, p)) > 0)
		r.out.append(b, n);
	const int st = pclose(p);
	r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
	return r;
}

} // namespace testcmd
