// The mpcal command line end to end: exit codes and messages for good and bad
// sessions, the calibration file's exact shape, apply/check, history, imu_tk's
// raw-count layout.
#include "calib_corpus.hpp"
#include "calib_schema.hpp"
#include "core/calibration.hpp"
#include "core/model.hpp"
#include "run_command.hpp"
#include "synth.hpp"

#include <cstdio>
#include <fstream>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sstream>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

namespace
{

using Result = testcmd::Result;

Result run_mpcal(const std::string &args)
{
	return testcmd::run(std::string(MPCAL_EXE) + " " + args);
}

std::string tmp(const std::string &name)
{
	return testing::TempDir() + "/mpcal_cli_" + name;
}

std::string write_session(const std::string &name, const synth::SessionSpec &sp,
                          const char *sep = ",", bool header = true)
{
	const std::string p = tmp(name);
	synth::write_text(p, synth::make_session(sp), header, sep);
	return p;
}

void write_file(const std::string &p, const std::string &text)
{
	std::ofstream(p) << text;
}

bool contains(const std::string &s, const std::string &what)
{
	return s.find(what) != std::string::npos;
}

} // namespace

TEST(Cli, HelpAndUsageErrors)
{
	Result r = run_mpcal("--help");
	EXPECT_EQ(r.code, 0);
	EXPECT_TRUE(contains(r.out, "Exit status")) << r.out;
	r = run_mpcal("fit --help");
	EXPECT_EQ(r.code, 0);
	EXPECT_TRUE(contains(r.out, "--accel-unit")) << r.out;
	EXPECT_TRUE(contains(r.out, "--noise")) << r.out;
	EXPECT_EQ(run_mpcal("").code, 64);
	EXPECT_EQ(run_mpcal("fit --bogus x").code, 64);
	EXPECT_EQ(run_mpcal("frobnicate").code, 64);
	r = run_mpcal("fit " + tmp("nonexistent.csv") + " -o " + tmp("x.json"));
	EXPECT_EQ(r.code, 66) << r.out;
	synth::SessionSpec sp;
	const std::string in = write_session("usage.csv", sp);
	r = run_mpcal("fit " + in); // no -o
	EXPECT_EQ(r.code, 64) << r.out;
	r = run_mpcal("fit " + in + " -o " + tmp("x.json") + " --accel-unit furlongs");
	EXPECT_EQ(r.code, 64) << r.out;
}

TEST(Cli, FitWritesTheCalibrationFileInExactlyTheDocumentedShape)
{
	synth::SessionSpec sp;
	sp.g = 9.80062 / 9.80665; // latitude 45 deg local gravity, in g
	const std::string in = write_session("good.csv", sp);
	const std::string out = tmp("good.json"), hist = tmp("hist.csv");
	const Result r = run_mpcal("fit " + in + " -o " + out + " --latitude 45 --history " + hist);
	ASSERT_EQ(r.code, 0) << r.out;
	EXPECT_TRUE(contains(r.out, "theta_zx (rad)")) << r.out;
	EXPECT_TRUE(contains(r.out, "sigma (jackknife)")) << r.out;
	EXPECT_TRUE(contains(r.out, "condition number")) << r.out;
	std::ifstream f(out);
	const nlohmann::ordered_json j = nlohmann::ordered_json::parse(f);
	std::vector<std::string> top;
	for (auto it = j.begin(); it != j.end(); ++it)
		top.push_back(it.key());
	EXPECT_EQ(top, (std::vector<std::string>{"format", "version", "created", "sensor",
	                                         "accelerometer"}));
	EXPECT_EQ(j["format"], "mpcal-calibration");
	EXPECT_EQ(j["version"], 1);
	const auto &a = j["accelerometer"];
	std::vector<std::string> keys;
	for (auto it = a.begin(); it != a.end(); ++it)
		keys.push_back(it.key());
	EXPECT_EQ(keys, (std::vector<std::string>{
	                    "model", "input_unit", "output_unit", "bias", "scale", "misalignment",
	                    "parameter_order", "covariance", "sigma", "sigma_jackknife", "fit"}));
	EXPECT_EQ(a["model"], "eq10");
	EXPECT_EQ(a["input_unit"], "g");
	EXPECT_EQ(a["covariance"].size(), 9u);
	EXPECT_EQ(a["covariance"][4].size(), 9u);
	std::vector<std::string> fk;
	for (auto it = a["fit"].begin(); it != a["fit"].end(); ++it)
		fk.push_back(it.key());
	EXPECT_EQ(fk, (std::vector<std::string>{"poses", "iterations", "rms_residual", "gravity",
	                                        "converged"}));
	EXPECT_EQ(a["fit"]["poses"], 39);
	EXPECT_EQ(a["fit"]["converged"], true);
	EXPECT_NEAR(a["fit"]["gravity"].get<double>(), 9.80620, 1e-4);
	// values within 5 sigma of the truth
	const mpcal::Vec9 t = synth::table1();
	const double v[9] = {a["bias"][0],
	                     a["bias"][1],
	                     a["bias"][2],
	                     a["scale"][0],
	                     a["scale"][1],
	                     a["scale"][2],
	                     a["misalignment"]["yz"],
	                     a["misalignment"]["zx"],
	                     a["misalignment"]["zy"]};
	for (int k = 0; k < 9; ++k)
		EXPECT_LT(std::fabs(v[k] - t[k]), 5 * a["sigma"][k].get<double>())
		    << mpcal::kParamNames[k];
	// the strict reader accepts what the writer wrote, and so does the grammar
	EXPECT_NO_THROW(mpcal::Calibration::load(out));
	const Result schema = testcmd::check_calibration_schema(out);
	EXPECT_EQ(schema.code, 0) << schema.out;
	// history: one row per iteration plus the start, 12 columns
	std::ifstream h(hist);
	std::string line;
	int rows = 0;
	std::getline(h, line);
	EXPECT_EQ(line, "iteration,cost,lambda,bx,by,bz,sx,sy,sz,theta_yz,theta_zx,theta_zy");
	while (std::getline(h, line))
		++rows;
	EXPECT_EQ(rows, a["fit"]["iterations"].get<int>() + 1);

	// apply and check
	const std::string cal = tmp("good_cal.csv");
	Result ap = run_mpcal("apply " + out + " " + in + " -o " + cal);
	ASSERT_EQ(ap.code, 0) << ap.out;
	Result ck = run_mpcal("check " + out + " " + in);
	EXPECT_EQ(ck.code, 0) << ck.out;
	EXPECT_TRUE(contains(ck.out, "consistent with the noise")) << ck.out;
	// applying to data declared in another unit is refused
	Result bad = run_mpcal("apply " + out + " " + in + " -o " + cal + " --accel-unit m/s2");
	EXPECT_EQ(bad.code, 65) << bad.out;
	EXPECT_TRUE(contains(bad.out, "input unit is g")) << bad.out;
}

TEST(Cli, SixAxisAlignedPosesGiveTheObservabilityError)
{
	synth::SessionSpec sp;
	sp.dirs = synth::six_faces(0.02);
	const Result r =
	    run_mpcal("fit " + write_session("six.csv", sp) + " -o " + tmp("six.json"));
	EXPECT_EQ(r.code, 3) << r.out;
	EXPECT_TRUE(contains(r.out, "axis-aligned")) << r.out;
	EXPECT_TRUE(contains(r.out, "rank 6 of 9")) << r.out;
	EXPECT_FALSE(contains(r.out, "wrote")) << r.out;
	// the classic methods run on them
	const Result c = run_mpcal("fit " + tmp("six.csv") + " --method six-position");
	EXPECT_EQ(c.code, 0) << c.out;
	EXPECT_TRUE(contains(c.out, "eq. 4-5")) << c.out;
	EXPECT_TRUE(contains(c.out, "eq. 6")) << c.out;
}

TEST(Cli, TooFewPosesAndARepeatedPose)
{
	synth::SessionSpec sp;
	sp.dirs.resize(8);
	Result r = run_mpcal("fit " + write_session("few.csv", sp) + " -o " + tmp("few.json"));
	EXPECT_EQ(r.code, 3) << r.out;
	EXPECT_TRUE(contains(r.out, "8 static poses")) << r.out;
	EXPECT_TRUE(contains(r.out, "at least 12")) << r.out;
	// one pose repeated: 20 poses, all the same orientation (lifted and put back)
	synth::SessionSpec rp;
	rp.dirs.assign(20, synth::paper39()[5]);
	rp.dirs[3] = synth::paper39()[5] * 1.0;
	// lift between placements so the detector sees 20 separate poses
	std::vector<Eigen::Vector3d> d;
	for (int i = 0; i < 20; ++i) {
		d.push_back(synth::paper39()[5]);
		d.push_back(synth::paper39()[6]);
	}
	rp.dirs = d;
	r = run_mpcal("fit " + write_session("rep.csv", rp) + " -o " + tmp("rep.json"));
	EXPECT_EQ(r.code, 3) << r.out;
	EXPECT_TRUE(contains(r.out, "only 2 distinct orientations")) << r.out;
}

TEST(Cli, NaNTruncatedEmptyAndWrongUnit)
{
	synth::SessionSpec sp;
	const std::string good = write_session("base.csv", sp);
	std::ifstream in(good);
	std::stringstream ss;
	ss << in.rdbuf();
	std::string text = ss.str();
	// NaN in the middle
	std::string nan = text;
	size_t pos = 0;
	for (int i = 0; i < 5000; ++i)
		pos = nan.find('\n', pos) + 1;
	nan.insert(pos, "24.99,nan,0.1,0.9,0,0,0\n");
	write_file(tmp("nan.csv"), nan);
	Result r = run_mpcal("fit " + tmp("nan.csv") + " -o " + tmp("nan.json"));
	EXPECT_EQ(r.code, 65) << r.out;
	EXPECT_TRUE(contains(r.out, ":5001:")) << r.out;
	EXPECT_TRUE(contains(r.out, "not a finite number")) << r.out;
	// truncated last line (power cut while logging)
	std::string trunc = text.substr(0, text.size() - 20);
	write_file(tmp("trunc.csv"), trunc);
	r = run_mpcal("fit " + tmp("trunc.csv") + " -o " + tmp("trunc.json"));
	EXPECT_EQ(r.code, 65) << r.out;
	EXPECT_TRUE(contains(r.out, "truncated")) << r.out;
	r = run_mpcal("fit " + tmp("trunc.csv") + " -o " + tmp("trunc.json") + " --skip-bad-lines");
	EXPECT_EQ(r.code, 0) << r.out;
	// empty file
	write_file(tmp("empty.csv"), "");
	r = run_mpcal("fit " + tmp("empty.csv") + " -o " + tmp("empty.json"));
	EXPECT_EQ(r.code, 65) << r.out;
	EXPECT_TRUE(contains(r.out, "no samples")) << r.out;
	// m/s2 data declared as g: the norms are 9.8 "g"
	synth::SessionSpec si = sp;
	si.g = 9.80665;
	si.accel = synth::table1() * 0.0;
	si.accel_sigma *= 9.80665;
	r = run_mpcal("fit " + write_session("si.csv", si) + " -o " + tmp("si.json") +
	              " --accel-unit g --static-factor 30");
	EXPECT_EQ(r.code, 65) << r.out;
	EXPECT_TRUE(contains(r.out, "look like m/s2")) << r.out;
	// and declared correctly it fits, with biases in m/s2
	r = run_mpcal("fit " + tmp("si.csv") + " -o " + tmp("si.json") + " --accel-unit m/s2");
	EXPECT_EQ(r.code, 0) << r.out;
	EXPECT_TRUE(contains(r.out, "bx (m/s2)")) << r.out;
}

TEST(Cli, ImuTkTextLayoutWithRawCountsAt100Hz)
{
	// imu_tk's acc file: "t ax ay az", whitespace, no header, raw counts with an
	// offset of 32768, 100 Hz.
	synth::SessionSpec sp;
	sp.fs = 100.0;
	sp.accel_sigma = ADIS_ACCEL_NOISE_DENSITY_G_RTHZ * std::sqrt(50.0);
	sp.with_gyro = false;
	sp.dwell_s = 6.0;
	const mpcal::Series s = synth::make_session(sp);
	const double lsb = 1.0 / 4096.0; // 4096 counts per g
	FILE *f = std::fopen(tmp("imutk.mat").c_str(), "w");
	for (size_t i = 0; i < s.size(); ++i)
		std::fprintf(f, "%.10e   %.0f   %.0f   %.0f\n", 1.4e3 + s.t[i],
		             std::round(s.acc[i][0] / lsb) + 32768,
		             std::round(s.acc[i][1] / lsb) + 32768,
		             std::round(s.acc[i][2] / lsb) + 32768);
	std::fclose(f);
	const Result r =
	    run_mpcal("fit " + tmp("imutk.mat") +
	              " --accel-unit counts --accel-offset 32768 --accel-lsb 0.000244140625 -o " +
	              tmp("imutk.json"));
	ASSERT_EQ(r.code, 0) << r.out;
	const mpcal::Calibration c = mpcal::Calibration::load(tmp("imutk.json"));
	const Result schema = testcmd::check_calibration_schema(tmp("imutk.json"));
	EXPECT_EQ(schema.code, 0) << schema.out;
	ASSERT_TRUE(c.accelerometer);
	for (int k = 0; k < 9; ++k)
		EXPECT_LT(std::fabs(c.accelerometer->p[k] - synth::table1()[k]),
		          5 * c.accelerometer->sigma[k])
		    << mpcal::kParamNames[k];
	EXPECT_EQ(c.sensor["accel_counts"]["offset"], 32768.0);
	EXPECT_NEAR(c.sensor["sample_rate_hz"].get<double>(), 100.0, 1e-6);
}

TEST(Cli, DetectListsKeptAndRejectedIntervalsWithReasons)
{
	synth::SessionSpec sp;
	sp.dirs.resize(14);
	sp.dwell_s = 5.0;
	// one pose held too briefly
	synth::SessionSpec sp2 = sp;
	mpcal::Series a = synth::make_session(sp);
	sp2.dirs = {synth::paper39()[20], synth::paper39()[21]};
	sp2.dwell_s = 1.5;
	sp2.rest_s = 1.5;
	mpcal::Series b = synth::make_session(sp2);
	const double off = a.t.back() + 0.005;
	for (size_t i = 0; i < b.size(); ++i) {
		a.t.push_back(b.t[i] + off);
		a.acc.push_back(b.acc[i]);
		a.gyr.push_back(b.gyr[i]);
	}
	synth::write_text(tmp("det.csv"), a);
	const Result r = run_mpcal("detect " + tmp("det.csv"));
	EXPECT_EQ(r.code, 0) << r.out;
	EXPECT_TRUE(contains(r.out, "rejected: too short")) << r.out;
	EXPECT_TRUE(contains(r.out, "14 static poses")) << r.out;
	// a restless start breaks nothing with the datasheet anchor, and is named with --noise rest
	synth::SessionSpec sh = sp;
	sh.rest_s = 10.0;
	mpcal::Series c = synth::make_session(sh);
	for (size_t i = 0; i < 1000; ++i)
		c.acc[i][0] += 0.2 * std::sin(i * 0.3);
	synth::write_text(tmp("restless.csv"), c);
	Result d = run_mpcal("detect " + tmp("restless.csv"));
	EXPECT_EQ(d.code, 0) << d.out;
	EXPECT_TRUE(contains(d.out, "14 static poses")) << d.out;
	Result e = run_mpcal("detect " + tmp("restless.csv") + " --noise rest --rest 5");
	EXPECT_EQ(e.code, 65) << e.out;
	EXPECT_TRUE(contains(e.out, "not still")) << e.out;
}

TEST(Cli, CaptureSkipsWithoutSocketCan)
{
	const int fd = ::socket(29 /* PF_CAN */, 3 /* SOCK_RAW */, 1 /* CAN_RAW */);
	if (fd < 0) {
		const Result r =
		    run_mpcal("capture --can vcan0 -o " + tmp("cap.candump") + " --duration 1");
		EXPECT_EQ(r.code, 69) << r.out;
		EXPECT_TRUE(contains(r.out, "SocketCAN")) << r.out;
		GTEST_SKIP() << "no PF_CAN on this machine: capture cannot be exercised";
	}
	::close(fd);
	const Result r =
	    run_mpcal("capture --can vcan0 -o " + tmp("cap.candump") + " --duration 1");
	// with PF_CAN but no vcan0 the error is clear; with vcan0 it records nothing in 1 s
	EXPECT_TRUE(r.code == 0 || r.code == 69) << r.out;
}

TEST(Cli, PathsAreOpenedWithoutBlockingAndRefusedByKind)
{
	// Every path from the user: a FIFO nobody writes to or reads from must not hang
	// mpcal (the commands run under a timeout that would end them with -1).
	synth::SessionSpec sp;
	sp.g = 9.80062 / 9.80665;
	const std::string in = write_session("fifo_base.csv", sp);
	const std::string cal = tmp("fifo_cal.json");
	ASSERT_EQ(run_mpcal("fit " + in + " --latitude 45 -o " + cal).code, 0);
	const std::string fifo = tmp("a.fifo");
	std::remove(fifo.c_str());
	ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
	const std::string mp = "timeout 20 " + std::string(MPCAL_EXE) + " ";
	auto run = [&](const std::string &args) { return testcmd::run(mp + args); };
	// inputs: a calibration file must be a regular file; a session FIFO needs --format
	for (const std::string &c :
	     {std::string("apply ") + fifo + " " + in + " -o " + tmp("x.csv"),
	      std::string("check ") + fifo + " " + in,
	      std::string("apply /tmp ") + in + " -o " + tmp("x.csv"),
	      std::string("check /dev/zero ") + in}) {
		const Result r = run(c);
		EXPECT_EQ(r.code, 66) << c << ": " << r.out;
		EXPECT_TRUE(contains(r.out, "not a regular file")) << r.out;
	}
	Result r = run("fit " + fifo + " --latitude 45 -o " + tmp("y.json"));
	EXPECT_EQ(r.code, 64) << r.out;
	EXPECT_TRUE(contains(r.out, "--format")) << r.out;
	r = run("detect /tmp");
	EXPECT_EQ(r.code, 66) << r.out;
	EXPECT_TRUE(contains(r.out, "a directory, not a regular file")) << r.out;
	// outputs: a FIFO without a reader is refused at once, never waited on
	for (const std::string &c :
	     {"fit " + in + " --latitude 45 -o " + fifo,
	      "fit " + in + " --latitude 45 -o " + tmp("z.json") + " --history " + fifo,
	      "apply " + cal + " " + in + " -o " + fifo, "kf " + in + " -o " + fifo}) {
		r = run(c);
		EXPECT_EQ(r.code, 73) << c << ": " << r.out;
		EXPECT_TRUE(contains(r.out, "a FIFO that no reader holds open")) << r.out;
	}
	r = run("fit " + in + " --latitude 45 -o /tmp");
	EXPECT_EQ(r.code, 73) << r.out;
	// a FIFO with a reader, and a character device, are written in place
	r = testcmd::run("cat " + fifo + " > " + tmp("from_fifo.json") + " & sleep 0.5; " + mp +
	                 "fit " + in + " --latitude 45 -o " + fifo + "; wait");
	EXPECT_EQ(r.code, 0) << r.out;
	EXPECT_TRUE(contains(testcmd::read_file(tmp("from_fifo.json")), "mpcal-calibration"));
	r = run("fit " + in + " --latitude 45 -o /dev/null");
	EXPECT_EQ(r.code, 0) << r.out;
	struct stat st {
	};
	ASSERT_EQ(::stat("/dev/null", &st), 0);
	EXPECT_TRUE(S_ISCHR(st.st_mode)) << "/dev/null was replaced";
	std::remove(fifo.c_str());
}

TEST(Cli, OptionValuesAndInputAreQuotedInMessages)
{
	// an escape sequence in an option value (CLI11's message) and in a session's field
	const Result r = run_mpcal("fit x.csv -o y.json --rate \"$(printf '\\033[2Jabc')\"");
	EXPECT_EQ(r.code, 64) << r.out;
	EXPECT_EQ(r.out.find('\x1b'), std::string::npos) << r.out;
	EXPECT_TRUE(contains(r.out, "\\x1b[2Jabc")) << r.out;
	write_file(tmp("esc.csv"), "t,ax,ay,az\n0,1,\x1b[31m" + std::string(5000, 'x') + ",1\n");
	const Result t = run_mpcal("detect " + tmp("esc.csv"));
	EXPECT_EQ(t.code, 65) << t.out;
	EXPECT_EQ(t.out.find('\x1b'), std::string::npos) << t.out;
	EXPECT_LT(t.out.size(), 400u) << t.out;
	EXPECT_TRUE(contains(t.out, "(5005 bytes)")) << t.out;
}

// Every file of the calibration conformance corpus through apply and check: an
// invalid one is bad input (65) named in the message, never an internal error (70).
TEST(Cli, CheckAndApplyClassifyTheCalibrationCorpus)
{
	synth::SessionSpec sp;
	const std::string in = write_session("corpus_session.csv", sp);
	for (const auto &f : calib_corpus::files("invalid"))
		for (const std::string &cmd :
		     {"check '" + f + "' " + in,
		      "apply '" + f + "' " + in + " -o " + tmp("corpus.csv")}) {
			const Result r = run_mpcal(cmd);
			EXPECT_EQ(r.code, 65) << cmd << "\n" << r.out;
			EXPECT_TRUE(contains(r.out, f + ": not a valid mpcal calibration file") ||
			            contains(r.out, f + ": calibration file version"))
			    << r.out;
		}
	for (const auto &f : calib_corpus::files("valid"))
		for (const std::string &cmd :
		     {"check '" + f + "' " + in,
		      "apply '" + f + "' " + in + " -o " + tmp("corpus.csv")}) {
			const Result r = run_mpcal(cmd);
			// the session may not fit the file (its units, its numbers): 65 then, or
			// 3 for a check whose norms disagree; the file itself is read
			EXPECT_TRUE(r.code == 0 || r.code == 3 || r.code == 65) << cmd << "\n"
			                                                        << r.out;
			EXPECT_FALSE(contains(r.out, "not a valid mpcal calibration file"))
			    << r.out;
		}
}
