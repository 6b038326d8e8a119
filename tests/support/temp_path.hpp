// Temporary files of the tests, named after the process too: test runs of several
// build trees share the temporary folder and would otherwise write each other's files.
#pragma once

#include <gtest/gtest.h>
#include <string>
#include <unistd.h>

inline std::string per_process_temp_path(const std::string &name)
{
	return testing::TempDir() + "/" + std::to_string(::getpid()) + "_" + name;
}
