// The calibration conformance corpus (tests/data/calibration/{valid,invalid}) and
// inputs derived from it for comparing the two calibration readers: byte flips,
// deletions, duplications and number edits, reproducible from a seed.
#pragma once

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

namespace calib_corpus
{

// The .json files of tests/data/calibration/KIND, sorted.
inline std::vector<std::string> files(const char *kind)
{
	std::vector<std::string> out;
	const std::string dir = std::string(MPCAL_TEST_DATA_DIR) + "/calibration/" + kind;
	for (const auto &e : std::filesystem::directory_iterator(dir))
		if (e.path().extension() == ".json")
			out.push_back(e.path().string());
	std::sort(out.begin(), out.end());
	return out;
}

inline std::string read(const std::string &path)
{
	std::ifstream in(path, std::ios::binary);
	return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// The numbers an edit puts in place of a number: the grammar's boundaries, their
// neighbours and what a double cannot hold.
inline const std::vector<std::string> &edge_numbers()
{
	static const std::vector<std::string> n = {
	    "0",
	    "-0",
	    "1",
	    "1.0",
	    "1e0",
	    "0.5",
	    "-0.5",
	    "0.4999999999",
	    "-0.49999999999",
	    "0.2",
	    "-0.2",
	    "0.2000000001",
	    "5",
	    "-5.0",
	    "5.0000001",
	    "300",
	    "-300.0001",
	    "49.03325",
	    "49.033249999999995",
	    "5.235987755982989",
	    "5.23598775598299",
	    "39.0",
	    "39.5",
	    "-1",
	    "1e999",
	    "-1e400",
	    "1e-400",
	    "4294967297",
	    "18446744073709551617",
	    "1.00000000000000000000001",
	    "123456789012345678901234567890123456789012345678901234567890123",
	    "1234567890123456789012345678901234567890123456789012345678901234",
	    "200",
	    "200.1",
	    "0.1",
	    "0.10001",
	    "9.80665",
	    "9.81",
	    "1e308",
	    "2e308"};
	return n;
}

// One mutation of text, chosen by rng.
inline std::string mutate(const std::string &text, std::mt19937 &rng)
{
	std::string t = text;
	if (t.empty())
		return "{";
	auto pick = [&](size_t n) { return std::uniform_int_distribution<size_t>(0, n - 1)(rng); };
	switch (pick(6)) {
	case 0: { // flip one bit
		const size_t i = pick(t.size());
		t[i] = static_cast<char>(t[i] ^ (1 << pick(8)));
		break;
	}
	case 1: { // set a byte to one JSON cares about
		static const char bytes[] = "{}[]\",:\\0 e.-+\x80\xff\xef\x00";
		t[pick(t.size())] = bytes[pick(sizeof bytes - 1)];
		break;
	}
	case 2: { // delete a run
		const size_t i = pick(t.size()), n = 1 + pick(std::min<size_t>(64, t.size() - i));
		t.erase(i, n);
		break;
	}
	case 3: { // duplicate a run in place
		const size_t i = pick(t.size()), n = 1 + pick(std::min<size_t>(256, t.size() - i));
		t.insert(i, t.substr(i, n));
		break;
	}
	default: { // replace a number by an edge case
		std::vector<size_t> starts;
		for (size_t i = 0; i < t.size(); ++i)
			if ((t[i] == '-' || (t[i] >= '0' && t[i] <= '9')) &&
			    (i == 0 || std::string(" [:,\t\n").find(t[i - 1]) != std::string::npos))
				starts.push_back(i);
		if (starts.empty())
			break;
		const size_t i = starts[pick(starts.size())];
		size_t e = i + 1;
		while (e < t.size() &&
		       std::string("0123456789.eE+-").find(t[e]) != std::string::npos)
			++e;
		const auto &n = edge_numbers();
		t.replace(i, e - i, n[pick(n.size())]);
		break;
	}
	}
	return t;
}

} // namespace calib_corpus
