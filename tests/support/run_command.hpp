// Runs a shell command for the tests that drive the project's programs (mpcal, adisd,
// adis-emu) as a user would: its exit status (-1 if it did not exit) and everything it
// wrote to stdout and stderr; and reads back a file such a program wrote.
#pragma once

#include <cstdio>
#include <fstream>
#include <iterator>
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

// The whole file as text; empty if it cannot be read.
inline std::string read_file(const std::string &path)
{
	std::ifstream in(path, std::ios::binary);
	return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

} // namespace testcmd
