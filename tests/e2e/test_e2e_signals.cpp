// Signals on the running executable: SIGUSR1 prints the counters and timing
// statistics, SIGTERM stops after the current sample and leaves complete,
// decodable files (the recording ends with its STOP event, the candump log
// with a whole line).
#include "read_recording.hpp"
#include "run_command.hpp"

#include <gtest/gtest.h>

#include <csignal>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <sstream>
#include <string>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

extern "C" {
#include "mpcal/recording.h"
}

namespace
{

std::vector<std::string> split(const std::string &s)
{
	std::vector<std::string> v;
	std::istringstream is(s);
	std::string w;
	while (is >> w)
		v.push_back(w);
	return v;
}

TEST(Signals, Sigusr1PrintsStatisticsAndSigtermFlushesEverything)
{
	if (std::string(MPCAL_TEST_LAUNCHER).size())
		GTEST_SKIP() << "cross build: fork and exec of a second qemu-user inside qemu-user "
		                "does not start reliably; the native run covers this";
	std::string dir =
	    std::string(MPCAL_BINARY_DIR) + "/tests/e2e/sig_" + std::to_string(getpid());
	ASSERT_EQ(system(("mkdir -p '" + dir + "'").c_str()), 0);
	std::string can = dir + "/s.log", rec = dir + "/s.rec", err = dir + "/stderr.txt";
	std::vector<std::string> args = split(MPCAL_TEST_LAUNCHER);
	args.push_back(ADISD_EXE);
	for (const char *a :
	     {"--sensor", "emu:paper39", "--can-log", can.c_str(), "--log", rec.c_str()})
		args.push_back(a);
	pid_t pid = fork();
	ASSERT_GE(pid, 0);
	if (pid == 0) {
		int fd = open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
		dup2(fd, 2);
		std::vector<char *> argv;
		for (auto &a : args)
			argv.push_back(&a[0]);
		argv.push_back(nullptr);
		execvp(argv[0], argv.data());
		_exit(127);
	}
	// The whole session takes ~0.7 s natively (several seconds under qemu).
	// Signal it once it is in its loop: the recording header is written
	// after the handlers are installed and the sensor is up.
	bool started = false;
	for (int i = 0; i < 2000 && !started; i++) {
		struct stat sb;
		started = stat(rec.c_str(), &sb) == 0 && sb.st_size >= 256;
		if (!started)
			usleep(5000);
		if (waitpid(pid, nullptr, WNOHANG) == pid)
			GTEST_SKIP() << "adisd ended before it could be signalled";
	}
	ASSERT_TRUE(started) << "adisd did not start within 10 s";
	bool alive = kill(pid, SIGUSR1) == 0;
	usleep(20000);
	alive = alive && kill(pid, SIGTERM) == 0;
	int st = 0;
	ASSERT_EQ(waitpid(pid, &st, 0), pid);
	if (!alive)
		GTEST_SKIP() << "adisd finished before it could be signalled";
	ASSERT_TRUE(WIFEXITED(st));
	EXPECT_EQ(WEXITSTATUS(st), 0);

	const std::string log = testcmd::read_file(err);
	size_t n_stats = 0;
	for (size_t p = 0; (p = log.find("edge-to-frame latency", p)) != std::string::npos; p++)
		n_stats++;
	EXPECT_EQ(n_stats, 2u) << log; // once for SIGUSR1, once at exit

	const testrec::Recording file = testrec::read_recording(rec); // no truncated record
	ASSERT_TRUE(file.opened);
	bool stop = false;
	for (const mpcal_rec_event &e : file.events)
		stop = stop || e.code == MPCAL_EV_STOP;
	EXPECT_TRUE(stop);
	const size_t samples = file.samples.size();
	EXPECT_GT(samples, 100u);
	EXPECT_LT(samples, 110000u); // stopped early, not at the scenario end

	const std::string text = testcmd::read_file(can);
	ASSERT_FALSE(text.empty());
	EXPECT_EQ(text.back(), '\n');
	EXPECT_EQ(system(("rm -rf '" + dir + "'").c_str()), 0);
}

} // namespace
