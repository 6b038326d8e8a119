// The mpcal command line end to end: exit codes and messages for good and bad
// sessions, the calibration file's exact shape, apply/check, history, imu_tk's
// raw-count layout.
#include "calib_corpus.hpp"
#include "calib_schema.hpp"
#include "core/calibration.hpp"
#include "core/model.hpp"
#include "run_command.hpp"
#include "synth.hpp"
#include "temp_path.hpp"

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
	return per_process_temp_path("mpcal_cli_" + name);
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
	                                         "accelerometer", "noise"}));
	// the noise measured on the session's initial rest, in Kalibr's SI units
	const auto &nz = j["noise"];
	std::vector<std::string> nk;
	for (auto it = nz.begin(); it != nz.end(); ++it)
		nk.push_back(it.key());
	EXPECT_EQ(
	    nk, (std::vector<std::string>{"origin", "update_rate_hz", "accelerometer_noise_density",
	                                  "accelerometer_random_walk", "gyroscope_noise_density",
	                                  "gyroscope_random_walk", "accelerometer", "gyroscope"}));
	EXPECT_GT(nz["accelerometer_noise_density"].get<double>(), 0);
	EXPECT_EQ(nz["accelerometer"]["unit"], "g");
	EXPECT_TRUE(contains(r.out, "noise (measured on ")) << r.out;
	EXPECT_EQ(j["format"], "mpcal-calibration");
	EXPECT_EQ(j["version"], 1);
	const auto &a = j["accelerometer"];
	std::vector<std::string> keys;
	for (auto it = a.begin(); it != a.end(); ++it)
		keys.push_back(it.key());
	EXPECT_EQ(keys,
	          (std::vector<std::string>{"model", "input_unit", "output_unit", "bias", "scale",
	                                    "misalignment", "parameter_order", "covariance",
	                                    "sigma", "sigma_jackknife", "sigma_white", "fit"}));
	EXPECT_EQ(a["model"], "eq10");
	EXPECT_EQ(a["input_unit"], "g");
	EXPECT_EQ(a["covariance"].size(), 9u);
	EXPECT_EQ(a["covariance"][4].size(), 9u);
	std::vector<std::string> fk;
	for (auto it = a["fit"].begin(); it != a["fit"].end(); ++it)
		fk.push_back(it.key());
	EXPECT_EQ(fk, (std::vector<std::string>{"poses", "iterations", "rms_residual", "gravity",
	                                        "converged", "bias_stability"}));
	// white noise only: the poses scatter no more than their noise says
	EXPECT_LT(a["fit"]["bias_stability"].get<double>(), 2e-4);
	// a text session says nothing of its sensor
	EXPECT_EQ(j["sensor"]["model"], "unknown");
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
	// the file is converted to the unit a session is declared in; numbers in g declared
	// as m/s2 are then refused for their norm
	Result bad = run_mpcal("apply " + out + " " + in + " -o " + cal + " --accel-unit m/s2");
	EXPECT_EQ(bad.code, 65) << bad.out;
	EXPECT_TRUE(contains(bad.out, "converted to m/s2")) << bad.out;
	EXPECT_TRUE(contains(bad.out, "they are not in m/s2")) << bad.out;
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
	sp2.dwell_s = 0.8;
	sp2.rest_s = 0.8;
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
	// a restless start breaks nothing (the anchor is then the quietest blocks), and is
	// named with --noise rest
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
		    run_mpcal("capture --can vcan0 -o " + tmp("cap.log") + " --duration 1");
		EXPECT_EQ(r.code, 69) << r.out;
		EXPECT_TRUE(contains(r.out, "SocketCAN")) << r.out;
		GTEST_SKIP() << "no PF_CAN on this machine: capture cannot be exercised";
	}
	::close(fd);
	const Result r = run_mpcal("capture --can vcan0 -o " + tmp("cap.log") + " --duration 1");
	// with PF_CAN but no vcan0 the error is clear; with vcan0 it records nothing in 1 s
	EXPECT_TRUE(r.code == 0 || r.code == 69) << r.out;
}

TEST(Cli, PathsAreOpenedWithoutBlockingAndRefusedByKind)
{
	// Every path from the user: a FIFO nobody writes to or reads from must not hang
	// mpcal (the commands run under a timeout that would end them with 124, long enough
	// for the sanitizer build on a busy machine: a blocked open would never return).
	synth::SessionSpec sp;
	sp.g = 9.80062 / 9.80665;
	const std::string in = write_session("fifo_base.csv", sp);
	const std::string cal = tmp("fifo_cal.json");
	ASSERT_EQ(run_mpcal("fit " + in + " --latitude 45 -o " + cal).code, 0);
	const std::string fifo = tmp("a.fifo");
	std::remove(fifo.c_str());
	ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
	const std::string mp = "timeout 90 " + std::string(MPCAL_EXE) + " ";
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

namespace
{

nlohmann::json load_json(const std::string &path)
{
	std::ifstream f(path);
	return nlohmann::json::parse(f);
}

} // namespace

TEST(Cli, TheFileIsWrittenInTheUnitAskedForAndAppliedInAnyUnit)
{
	synth::SessionSpec sp;
	const std::string in = write_session("units.csv", sp);
	ASSERT_EQ(run_mpcal("fit " + in + " --gravity 9.80665 -q -o " + tmp("units_g.json")).code,
	          0);
	const Result r = run_mpcal("fit " + in +
	                           " --gravity 9.80665 -q --accel-unit-out m/s2 "
	                           "--gyro-unit-out rad/s -o " +
	                           tmp("units_si.json"));
	ASSERT_EQ(r.code, 0) << r.out;
	const nlohmann::json g = load_json(tmp("units_g.json")),
	                     si = load_json(tmp("units_si.json"));
	EXPECT_EQ(si["accelerometer"]["input_unit"], "m/s2");
	EXPECT_EQ(si["accelerometer"]["output_unit"], "m/s2");
	for (int k = 0; k < 3; ++k) {
		EXPECT_NEAR(si["accelerometer"]["bias"][k].get<double>(),
		            g["accelerometer"]["bias"][k].get<double>() * 9.80665, 1e-15);
		EXPECT_NEAR(si["accelerometer"]["sigma"][k].get<double>(),
		            g["accelerometer"]["sigma"][k].get<double>() * 9.80665, 1e-15);
		EXPECT_EQ(si["accelerometer"]["scale"][k], g["accelerometer"]["scale"][k]);
	}
	const Result schema = testcmd::check_calibration_schema(tmp("units_si.json"));
	EXPECT_EQ(schema.code, 0) << schema.out;
	EXPECT_EQ(run_mpcal("fit " + in + " --accel-unit-out ft/s2 -o " + tmp("u.json")).code, 64);
	EXPECT_EQ(run_mpcal("fit " + in + " --gyro-unit-out rpm -o " + tmp("u.json")).code, 64);

	// the m/s2 file applied to the session in g: the same samples as the g file
	const Result a1 =
	    run_mpcal("apply " + tmp("units_g.json") + " " + in + " -o " + tmp("units_g.csv"));
	const Result a2 =
	    run_mpcal("apply " + tmp("units_si.json") + " " + in + " -o " + tmp("units_si.csv"));
	ASSERT_EQ(a1.code, 0) << a1.out;
	ASSERT_EQ(a2.code, 0) << a2.out;
	EXPECT_TRUE(contains(a2.out, "accelerometer in m/s2, converted to g")) << a2.out;
	std::ifstream f1(tmp("units_g.csv")), f2(tmp("units_si.csv"));
	std::string l1, l2;
	std::getline(f1, l1);
	std::getline(f2, l2);
	EXPECT_EQ(l1, l2);
	double worst = 0;
	for (int n = 0; n < 2000 && std::getline(f1, l1) && std::getline(f2, l2); ++n) {
		double x1[4], x2[4];
		ASSERT_EQ(
		    std::sscanf(l1.c_str(), "%lf,%lf,%lf,%lf", &x1[0], &x1[1], &x1[2], &x1[3]), 4);
		ASSERT_EQ(
		    std::sscanf(l2.c_str(), "%lf,%lf,%lf,%lf", &x2[0], &x2[1], &x2[2], &x2[3]), 4);
		for (int k = 1; k < 4; ++k)
			worst = std::max(worst, std::fabs(x1[k] - x2[k]));
	}
	EXPECT_LT(worst, 1e-9);
	// and check takes it on the session in g
	const Result ck = run_mpcal("check " + tmp("units_si.json") + " " + in);
	EXPECT_EQ(ck.code, 0) << ck.out;

	// a session in m/s2 checked with the file in g
	synth::SessionSpec sm = sp;
	sm.g = 9.80665;
	sm.accel.head<3>() *= 9.80665;
	sm.accel_sigma *= 9.80665;
	sm.seed = 2;
	const std::string in_si = write_session("units_si_session.csv", sm);
	const Result ck2 =
	    run_mpcal("check " + tmp("units_g.json") + " " + in_si + " --accel-unit m/s2");
	EXPECT_EQ(ck2.code, 0) << ck2.out;
	EXPECT_TRUE(contains(ck2.out, "converted to m/s2")) << ck2.out;
}

TEST(Cli, BiasScaleModelOnSixFacesWritesAFileWithBothSigmas)
{
	synth::SessionSpec sp;
	sp.dirs = synth::six_faces(0.0);
	sp.dwell_s = 10.0;
	const std::string in = write_session("bs_six.csv", sp);
	const Result r = run_mpcal("fit " + in + " --latitude 45 --model bias-scale --compare -o " +
	                           tmp("bs_six.json"));
	ASSERT_EQ(r.code, 0) << r.out;
	EXPECT_TRUE(contains(r.out, "bias and scale")) << r.out;
	EXPECT_TRUE(contains(r.out, "jackknife: leaving out one pose")) << r.out;
	EXPECT_FALSE(contains(r.out, "warning: the eq. 6 residual")) << r.out;
	const nlohmann::json j = load_json(tmp("bs_six.json"));
	const auto &a = j["accelerometer"];
	EXPECT_EQ(a["model"], "bias-scale");
	EXPECT_EQ(a["fit"]["poses"], 6);
	const mpcal::Vec9 t = synth::table1();
	for (int k = 0; k < 3; ++k) {
		EXPECT_EQ(a["misalignment"][std::string("yz")].get<double>(), 0.0);
		const double sb = a["sigma"][k], sj = a["sigma_jackknife"][k];
		const double ss = a["sigma"][3 + k], sjs = a["sigma_jackknife"][3 + k];
		EXPECT_GT(sb, 0.0);
		EXPECT_GT(ss, 0.0);
		// white noise: the block jackknife agrees with the formal sigma (its own
		// spread with about 20 blocks per face is some 15 %)
		EXPECT_NEAR(sj / sb, 1.0, 0.5) << k;
		EXPECT_NEAR(sjs / ss, 1.0, 0.5) << k;
		EXPECT_EQ(a["sigma"][6 + k], 0.0);
		// the unit's biases are recovered; its scale factors up to what the angles
		// (held at zero) put into the norms, theta^2 / 2 < 1e-4
		EXPECT_LT(std::fabs(a["bias"][k].get<double>() - t[k]), 5 * sb);
		EXPECT_LT(std::fabs(a["scale"][k].get<double>() - t[3 + k]), 5 * ss + 1e-4);
	}
	EXPECT_NO_THROW(mpcal::Calibration::load(tmp("bs_six.json")));
	const Result schema = testcmd::check_calibration_schema(tmp("bs_six.json"));
	EXPECT_EQ(schema.code, 0) << schema.out;
	// eq10 on the same faces stays refused, and points at the bias-scale model
	const Result e10 = run_mpcal("fit " + in + " -o " + tmp("bs_six_eq10.json"));
	EXPECT_EQ(e10.code, 3) << e10.out;
	EXPECT_TRUE(contains(e10.out, "--model bias-scale")) << e10.out;
	EXPECT_EQ(run_mpcal("fit " + in + " --model bogus -o " + tmp("x.json")).code, 64);

	// faces that are not antiparallel: eq. 6 warns, the norm fit does not need them so
	sp.dirs = synth::six_faces(0.03);
	const std::string tilted = write_session("bs_tilted.csv", sp);
	const Result w = run_mpcal("fit " + tilted + " --method linear");
	EXPECT_EQ(w.code, 0) << w.out;
	EXPECT_TRUE(contains(w.out, "warning: the eq. 6 residual is far above")) << w.out;
}

TEST(Cli, OnePoseIsTooFewPosesAndFiveFacesAreNotSix)
{
	synth::SessionSpec sp;
	sp.dirs = {Eigen::Vector3d(0, 0, 1)};
	sp.rest_s = 20;
	const Result r =
	    run_mpcal("fit " + write_session("one.csv", sp) + " -o " + tmp("one.json"));
	EXPECT_EQ(r.code, 3) << r.out;
	EXPECT_TRUE(contains(r.out, "too few poses: 1 static pose;")) << r.out;
	EXPECT_FALSE(contains(r.out, "rank")) << r.out;
	const Result b =
	    run_mpcal("fit " + tmp("one.csv") + " --model bias-scale -o " + tmp("one.json"));
	EXPECT_EQ(b.code, 3) << b.out;
	EXPECT_TRUE(contains(b.out, "too few poses")) << b.out;
	// five faces and two repeats: the bias-scale fit says what is missing
	synth::SessionSpec five;
	five.dirs = synth::six_faces(0.0);
	five.dirs.erase(five.dirs.begin() + 1); // no -x face
	five.dirs.push_back(Eigen::Vector3d(0, 0, 1));
	five.dirs.push_back(Eigen::Vector3d(0, 1, 0));
	const Result f = run_mpcal("fit " + write_session("five.csv", five) +
	                           " --model bias-scale -o " + tmp("five.json"));
	EXPECT_EQ(f.code, 3) << f.out;
	EXPECT_TRUE(contains(f.out, "only 5 distinct orientations")) << f.out;
	EXPECT_TRUE(contains(f.out, "needs the six faces")) << f.out;
}

TEST(Cli, OutliersAreNamedOrDroppedAndTheGravitySensitivityIsReported)
{
	synth::SessionSpec sp;
	mpcal::Series s = synth::make_session(sp);
	// pose 21 (0-based 20) carries a 10 mg error on x
	const double start = sp.rest_s + sp.dwell_s + 19 * (sp.move_s + sp.dwell_s) + sp.move_s;
	for (size_t i = 0; i < s.size(); ++i)
		if (s.t[i] >= start && s.t[i] < start + sp.dwell_s)
			s.acc[i][0] += 0.01;
	synth::write_text(tmp("outlier.csv"), s);
	Result r = run_mpcal("fit " + tmp("outlier.csv") + " -o " + tmp("named.json"));
	ASSERT_EQ(r.code, 0) << r.out;
	EXPECT_TRUE(contains(r.out, "outlier: pose 21")) << r.out;
	EXPECT_EQ(load_json(tmp("named.json"))["accelerometer"]["fit"]["poses"], 39);
	// no gravity given: guessed, and the report says so with what it costs
	EXPECT_TRUE(contains(r.out, "gravity: 0.01 m/s2 more in the gravity given moves sx"))
	    << r.out;
	EXPECT_TRUE(contains(r.out, "warning: the gravity was guessed")) << r.out;
	r = run_mpcal("fit " + tmp("outlier.csv") + " --gravity 9.8 --outliers drop -o " +
	              tmp("dropped.json"));
	ASSERT_EQ(r.code, 0) << r.out;
	EXPECT_TRUE(contains(r.out, "removed outlier: pose 21")) << r.out;
	EXPECT_FALSE(contains(r.out, "the gravity was guessed")) << r.out;
	const nlohmann::json d = load_json(tmp("dropped.json"));
	EXPECT_EQ(d["accelerometer"]["fit"]["poses"], 38);
	// without the bad pose the fit recovers the truth
	const mpcal::Vec9 t = synth::table1();
	for (int k = 0; k < 3; ++k)
		EXPECT_LT(std::fabs(d["accelerometer"]["bias"][k].get<double>() - t[k]),
		          5 * d["accelerometer"]["sigma"][k].get<double>());
	EXPECT_EQ(
	    run_mpcal("fit " + tmp("outlier.csv") + " --outliers keep -o " + tmp("x.json")).code,
	    64);
}

TEST(Cli, SensorModelIsRecordedAndCheckTakesTheStabilityFromTheCalibration)
{
	// A sensor 30 times quieter than the ADIS16350, white noise only.
	synth::SessionSpec sp;
	sp.accel_sigma /= 30;
	sp.gyro_sigma /= 30;
	const std::string in = write_session("quiet.csv", sp);
	const Result r =
	    run_mpcal("fit " + in + " --latitude 45 --sensor-model ACME-1 -o " + tmp("quiet.json"));
	ASSERT_EQ(r.code, 0) << r.out;
	nlohmann::json j = load_json(tmp("quiet.json"));
	EXPECT_EQ(j["sensor"]["model"], "ACME-1");
	// a fresh session of the same sensor passes
	sp.seed = 7;
	const std::string fresh = write_session("quiet_fresh.csv", sp);
	Result ck = run_mpcal("check " + tmp("quiet.json") + " " + fresh + " --latitude 45");
	EXPECT_EQ(ck.code, 0) << ck.out;
	EXPECT_TRUE(contains(ck.out, "fit.bias_stability")) << ck.out;
	// 0.1 % scale errors fail it (the ADIS16350's 0.7 mg would have hidden them)
	for (int k = 0; k < 3; ++k)
		j["accelerometer"]["scale"][k] =
		    j["accelerometer"]["scale"][k].get<double>() + 1e-3;
	std::ofstream(tmp("quiet_bad.json")) << j.dump(2);
	ck = run_mpcal("check " + tmp("quiet_bad.json") + " " + fresh + " --latitude 45");
	EXPECT_EQ(ck.code, 3) << ck.out;
	EXPECT_TRUE(contains(ck.out, "NOT consistent")) << ck.out;
	// the option still overrides the file's figure
	ck = run_mpcal("check " + tmp("quiet_bad.json") + " " + fresh +
	               " --latitude 45 --bias-stability 0.003");
	EXPECT_EQ(ck.code, 0) << ck.out;
	EXPECT_TRUE(contains(ck.out, "--bias-stability 0.003 g")) << ck.out;
}

// mpcal report: the fit's page, written whole; and what it says when it cannot be.
TEST(Cli, ReportWritesOneSelfContainedPageOrSaysWhyNot)
{
	synth::SessionSpec sp;
	const std::string in = write_session("report.csv", sp);
	const std::string page = tmp("report.html");
	std::remove(page.c_str());
	Result r = run_mpcal("report " + in + " --latitude 45 -o " + page);
	ASSERT_EQ(r.code, 0) << r.out;
	EXPECT_TRUE(contains(r.out, "report: " + page)) << r.out;
	EXPECT_TRUE(contains(r.out, "Drift budget")) << r.out;
	std::ifstream f(page);
	std::stringstream text;
	text << f.rdbuf();
	const std::string html = text.str();
	EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
	EXPECT_TRUE(contains(html, "content=\"default-src 'none';"));
	EXPECT_TRUE(contains(html, "Chart.js v3")); // inlined, not linked
	EXPECT_FALSE(contains(html, "<script src"));
	for (const char *id : {"sphere0", "residuals0", "history0_0", "drift_position", "kf_fig1"})
		EXPECT_TRUE(contains(html, std::string("<canvas id=\"") + id + "\"")) << id;
	// a session without gyro or temperature columns: those sections say so
	EXPECT_TRUE(contains(html, "No temperature in the input"));
	EXPECT_TRUE(contains(html, "No temperature model in this calibration"));

	// fit --report writes both files
	const std::string cal = tmp("report_cal.json"), page2 = tmp("report2.html");
	r = run_mpcal("fit " + in + " --latitude 45 -o " + cal + " --report " + page2);
	ASSERT_EQ(r.code, 0) << r.out;
	EXPECT_TRUE(std::ifstream(cal).good());
	EXPECT_TRUE(std::ifstream(page2).good());

	EXPECT_EQ(run_mpcal("report " + in).code, 64); // no -o
	EXPECT_EQ(run_mpcal("report " + in + " -o " + page + " --method six-position").code, 64);
	// without Chart.js: the path it looked at and the package that has it
	r = testcmd::run("env MPCAL_CHARTJS=" + tmp("no_chart.js") + " " + MPCAL_EXE + " report " +
	                 in + " --latitude 45 -o " + tmp("nochart.html"));
	EXPECT_EQ(r.code, 66);
	EXPECT_TRUE(contains(r.out, tmp("no_chart.js"))) << r.out;
	EXPECT_TRUE(contains(r.out, "libjs-chart.js")) << r.out;
	EXPECT_FALSE(std::ifstream(tmp("nochart.html")).good()); // nothing half written
}
