// Sessions from the emulator written as the common loggers export them (ROS 1
// rostopic CSV, a ROS 2 CSV export, imucal's pandas CSV with its index, Xsens MT
// Manager's export, imu_tk's two files, a phone logger's jittered 97.7 Hz stamps):
// each fits with the flags host/README.md documents and recovers the emulated unit
// within 3 sigma. A raw gyro bias of 5 deg/s costs no pose; two-second faces are
// found; a malformed line is named by file and line.
#include "core/calibration.hpp"
#include "core/detect.hpp"
#include "core/errors.hpp"
#include "core/input.hpp"
#include "emu_session.hpp"
#include "run_command.hpp"

#include "temp_path.hpp"

extern "C" {
#include "mpcal/physics.h"
}

#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <gtest/gtest.h>
#include <random>

using namespace mpcal;

namespace
{

const std::string kData = std::string(MPCAL_SOURCE_DIR) + "/tests/host/data/";
const std::string kSite = " --latitude 39.36 --height 200";
constexpr double kG0 = MPCAL_STANDARD_GRAVITY_MPS2;
constexpr double kRad = M_PI / 180.0;

std::string tmp(const std::string &name)
{
	return per_process_temp_path("mpcal_layout_" + name);
}

testcmd::Result run_mpcal(const std::string &args)
{
	return testcmd::run(std::string(MPCAL_EXE) + " " + args);
}

struct Session {
	emu::Scenario sc;
	Series s;
};

const Session &mc39()
{
	static const Session S = [] {
		Session x{emu::load(kData + "mc39.scn"), {}};
		x.s = emu::run(*x.sc, 11);
		return x;
	}();
	return S;
}

// A file written line by line with printf-style formats.
class Out
{
      public:
	explicit Out(const std::string &path) : f_(std::fopen(path.c_str(), "w"))
	{
		EXPECT_TRUE(f_ != nullptr) << path;
	}
	~Out()
	{
		if (f_)
			std::fclose(f_);
	}
	__attribute__((format(printf, 2, 3))) void put(const char *fmt, ...)
	{
		va_list args;
		va_start(args, fmt);
		std::vfprintf(f_, fmt, args);
		va_end(args);
	}

      private:
	FILE *f_;
};

// The nine covariance numbers of a ROS message.
std::string zeros9()
{
	return "0,0,0,0,0,0,0,0,0";
}

// ROS 1 `rostopic echo -p /imu`: %time and the stamp in ns, a text frame_id, SI units.
void write_ros1(const std::string &path, const Series &s)
{
	Out o(path);
	o.put("%%time,field.header.seq,field.header.stamp,field.header.frame_id,"
	      "field.orientation.x,field.orientation.y,field.orientation.z,field.orientation.w");
	for (int k = 0; k < 9; ++k)
		o.put(",field.orientation_covariance%d", k);
	o.put(",field.angular_velocity.x,field.angular_velocity.y,field.angular_velocity.z");
	for (int k = 0; k < 9; ++k)
		o.put(",field.angular_velocity_covariance%d", k);
	o.put(",field.linear_acceleration.x,field.linear_acceleration.y,"
	      "field.linear_acceleration.z");
	for (int k = 0; k < 9; ++k)
		o.put(",field.linear_acceleration_covariance%d", k);
	o.put("\n");
	for (size_t i = 0; i < s.size(); ++i) {
		const long long stamp = 1700000000000000000LL + std::llround(s.t[i] * 1e9);
		const long long recv = stamp + 1300000 + static_cast<long long>(i % 7) * 100000;
		const Eigen::Vector3d g = s.gyr[i] * kRad, a = s.acc[i] * kG0;
		o.put("%lld,%zu,%lld,imu_link,0,0,0,1,%s,%.9g,%.9g,%.9g,%s,%.9g,%.9g,%.9g,%s\n",
		      recv, i, stamp, zeros9().c_str(), g[0], g[1], g[2], zeros9().c_str(), a[0],
		      a[1], a[2], zeros9().c_str());
	}
}

// A ROS 2 CSV export of sensor_msgs/msg/Imu: the stamp in sec and nanosec fields.
void write_ros2(const std::string &path, const Series &s)
{
	Out o(path);
	o.put("header.stamp.sec,header.stamp.nanosec,header.frame_id,orientation.x,"
	      "orientation.y,orientation.z,orientation.w");
	for (int k = 0; k < 9; ++k)
		o.put(",orientation_covariance_%d", k);
	o.put(",angular_velocity.x,angular_velocity.y,angular_velocity.z");
	for (int k = 0; k < 9; ++k)
		o.put(",angular_velocity_covariance_%d", k);
	o.put(",linear_acceleration.x,linear_acceleration.y,linear_acceleration.z");
	for (int k = 0; k < 9; ++k)
		o.put(",linear_acceleration_covariance_%d", k);
	o.put("\r\n");
	for (size_t i = 0; i < s.size(); ++i) {
		const long long ns = std::llround(s.t[i] * 1e9) + 123456789LL;
		const Eigen::Vector3d g = s.gyr[i] * kRad, a = s.acc[i] * kG0;
		o.put("%lld,%lld,\"base imu\",0,0,0,1,%s,%.9g,%.9g,%.9g,%s,%.9g,%.9g,%.9g,%s\r\n",
		      1700000000LL + ns / 1000000000LL, ns % 1000000000LL, zeros9().c_str(), g[0],
		      g[1], g[2], zeros9().c_str(), a[0], a[1], a[2], zeros9().c_str());
	}
}

// A ROS 2 export through rosbags, messages flattened with '.' and written by Python's
// csv module: the bag's receive time first (timestamp_ns), each array one field of
// blank-separated numbers, unquoted.
void write_ros2_rosbags(const std::string &path, const Series &s)
{
	Out o(path);
	o.put("timestamp_ns,header.stamp.sec,header.stamp.nanosec,header.frame_id,"
	      "orientation.x,orientation.y,orientation.z,orientation.w,orientation_covariance,"
	      "angular_velocity.x,angular_velocity.y,angular_velocity.z,"
	      "angular_velocity_covariance,linear_acceleration.x,linear_acceleration.y,"
	      "linear_acceleration.z,linear_acceleration_covariance\n");
	const char *cov = "0.0 0.0 0.0 0.0 0.0 0.0 0.0 0.0 0.0";
	for (size_t i = 0; i < s.size(); ++i) {
		const long long ns = std::llround(s.t[i] * 1e9) + 123456789LL;
		const long long recv = 1700000000000000000LL + ns + 2000000 + (i % 5) * 300000;
		const Eigen::Vector3d g = s.gyr[i] * kRad, a = s.acc[i] * kG0;
		o.put("%lld,%lld,%lld,imu_link,0.0,0.0,0.0,1.0,%s,%.9g,%.9g,%.9g,%s,%.9g,%.9g,%.9g,"
		      "%s\n",
		      recv, 1700000000LL + ns / 1000000000LL, ns % 1000000000LL, cov, g[0], g[1],
		      g[2], cov, a[0], a[1], a[2], cov);
	}
}

// imucal's session as pandas writes it: the index column n_samples, m/s2 and deg/s.
void write_imucal(const std::string &path, const Series &s)
{
	Out o(path);
	o.put("\xEF\xBB\xBFn_samples,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z\n");
	for (size_t i = 0; i < s.size(); ++i) {
		const Eigen::Vector3d a = s.acc[i] * kG0;
		o.put("%zu,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", i, a[0], a[1], a[2], s.gyr[i][0],
		      s.gyr[i][1], s.gyr[i][2]);
	}
}

// Xsens MT Manager's export: '//' comments, tabs, PacketCounter and SampleTimeFine
// (ticks of 100 us), Acc in m/s2 and Gyr in rad/s, and a column we do not know.
void write_xsens(const std::string &path, const Series &s)
{
	Out o(path);
	o.put("// General information:\n//  MT Manager version: 2022.0.0\n"
	      "// Device information:\n//  DeviceId: 0080005B\n// Update rate: 204.8Hz\n");
	o.put("PacketCounter\tSampleTimeFine\tAcc_X\tAcc_Y\tAcc_Z\tGyr_X\tGyr_Y\tGyr_Z\t"
	      "StatusWord\n");
	for (size_t i = 0; i < s.size(); ++i) {
		const Eigen::Vector3d g = s.gyr[i] * kRad, a = s.acc[i] * kG0;
		o.put("%zu\t%lld\t%.9g\t%.9g\t%.9g\t%.9g\t%.9g\t%.9g\t3\n", i % 65536,
		      1000000LL + std::llround(s.t[i] * 1e4), a[0], a[1], a[2], g[0], g[1], g[2]);
	}
}

// imu_tk's two files: "t ax ay az" (m/s2) and "t gx gy gz" (rad/s).
void write_imu_tk(const std::string &acc, const std::string &gyr, const Series &s)
{
	Out a(acc), g(gyr);
	for (size_t i = 0; i < s.size(); ++i) {
		const Eigen::Vector3d w = s.gyr[i] * kRad, f = s.acc[i] * kG0;
		a.put("%.7f %.9g %.9g %.9g\n", s.t[i], f[0], f[1], f[2]);
		g.put("%.7f %.9g %.9g %.9g\n", s.t[i], w[0], w[1], w[2]);
	}
}

// A phone logger at 97.7 Hz: every second sample of the session, stamped at
// 1/97.7 s with steps jittered by up to +-50 % (stamp error up to a quarter period).
void write_jittered(const std::string &path, const Series &s, double *jitter_out)
{
	Out o(path);
	o.put("timestamp_ms,ax,ay,az,gx,gy,gz\n");
	std::mt19937 rng(5);
	std::uniform_real_distribution<double> U(-0.25, 0.25);
	const double T = 1000.0 / 97.7;
	for (size_t i = 0, k = 0; i < s.size(); i += 2, ++k) {
		const double t = (static_cast<double>(k) + U(rng)) * T;
		o.put("%.3f,%.7f,%.7f,%.7f,%.6f,%.6f,%.6f\n", t, s.acc[i][0], s.acc[i][1],
		      s.acc[i][2], s.gyr[i][0], s.gyr[i][1], s.gyr[i][2]);
	}
	*jitter_out = T;
}

// The fit recovers the emulated accelerometer within 3 of its sigmas; unit_scale
// converts the truth's g to the file's unit.
void expect_truth(const std::string &json, double unit_scale, const std::string &what)
{
	const Calibration c = Calibration::load(json);
	ASSERT_TRUE(c.accelerometer.has_value()) << what;
	Vec9 truth = emu::accel_truth(*mc39().sc);
	truth.head<3>() *= unit_scale;
	for (int k = 0; k < 9; ++k) {
		const double e = c.accelerometer->p[k] - truth[k], sd = c.accelerometer->sigma[k];
		EXPECT_LE(std::fabs(e), 3.0 * sd)
		    << what << ": " << kParamNames[k] << " off by " << e << ", sigma " << sd;
	}
}

void fit_layout(const std::string &file_args, const std::string &flags, double unit_scale,
                const std::string &what, size_t poses = 39)
{
	const std::string out = tmp(what + ".json");
	const testcmd::Result r =
	    run_mpcal("fit " + file_args + " " + flags + kSite + " -o " + out);
	ASSERT_EQ(r.code, 0) << what << "\n" << r.out;
	EXPECT_NE(r.out.find(std::to_string(poses) + " static poses"), std::string::npos)
	    << what << "\n"
	    << r.out;
	expect_truth(out, unit_scale, what);
	std::remove(out.c_str());
}

} // namespace

TEST(Layouts, Ros1RostopicCsvFitsWithItsUnits)
{
	const std::string p = tmp("ros1.csv");
	write_ros1(p, mc39().s);
	fit_layout(p, "--accel-unit m/s2 --gyro-unit rad/s", kG0, "ros1");
	std::remove(p.c_str());
}

TEST(Layouts, Ros2CsvExportFitsWithItsUnits)
{
	const std::string p = tmp("ros2.csv");
	write_ros2(p, mc39().s);
	fit_layout(p, "--accel-unit m/s2 --gyro-unit rad/s", kG0, "ros2");
	std::remove(p.c_str());
}

// The header stamp wins over the receive time, and an array of blank-separated
// numbers between the commas is one field, skipped.
TEST(Layouts, Ros2RosbagsExportWithArraysInOneFieldFits)
{
	const std::string p = tmp("ros2_rosbags.csv");
	write_ros2_rosbags(p, mc39().s);
	fit_layout(p, "--accel-unit m/s2 --gyro-unit rad/s", kG0, "ros2_rosbags");
	std::remove(p.c_str());
}

TEST(Layouts, ImucalCsvWithItsIndexFitsWithTheRate)
{
	const std::string p = tmp("imucal.csv");
	write_imucal(p, mc39().s);
	const testcmd::Result r = run_mpcal("detect " + p + " --accel-unit m/s2");
	EXPECT_EQ(r.code, 64) << r.out; // the index counts samples: the rate is needed
	EXPECT_NE(r.out.find("--rate"), std::string::npos) << r.out;
	fit_layout(p, "--accel-unit m/s2 --rate 204.8", kG0, "imucal");
	std::remove(p.c_str());
}

TEST(Layouts, XsensMtManagerExportFitsWithItsUnits)
{
	const std::string p = tmp("xsens.txt");
	write_xsens(p, mc39().s);
	fit_layout(p, "--accel-unit m/s2 --gyro-unit rad/s", kG0, "xsens");
	std::remove(p.c_str());
}

TEST(Layouts, ImuTkTwoFilesFit)
{
	const std::string a = tmp("imu_tk_acc.txt"), g = tmp("imu_tk_gyro.txt");
	write_imu_tk(a, g, mc39().s);
	fit_layout("--accel-file " + a + " --gyro-file " + g, "--accel-unit m/s2 --gyro-unit rad/s",
	           kG0, "imu_tk");
	// a line missing from one of them is named
	{
		std::ifstream in(g);
		std::string text((std::istreambuf_iterator<char>(in)),
		                 std::istreambuf_iterator<char>());
		const size_t cut = text.find('\n', text.size() / 2);
		const size_t next = text.find('\n', cut + 1);
		text.erase(cut + 1, next - cut);
		std::ofstream(g) << text;
	}
	const testcmd::Result r =
	    run_mpcal("fit --accel-file " + a + " --gyro-file " + g +
	              " --accel-unit m/s2 --gyro-unit rad/s -o " + tmp("x.json"));
	EXPECT_EQ(r.code, 65) << r.out;
	EXPECT_NE(r.out.find(g + ":"), std::string::npos) << r.out;
	EXPECT_NE(r.out.find("does not match"), std::string::npos) << r.out;
	std::remove(a.c_str());
	std::remove(g.c_str());
}

TEST(Layouts, ImuTkTwoFilesOfDifferentLengthsNameTheSampleLeftOver)
{
	const std::string a = tmp("imu_tk_short_acc.txt"), g = tmp("imu_tk_long_gyro.txt");
	write_imu_tk(a, g, mc39().s);
	// the accelerometer's file loses its last line: the gyro's last has no counterpart
	size_t lines = 0;
	{
		std::ifstream in(a);
		std::string text((std::istreambuf_iterator<char>(in)),
		                 std::istreambuf_iterator<char>());
		for (const char c : text)
			lines += c == '\n';
		text.erase(text.rfind('\n', text.size() - 2) + 1);
		std::ofstream(a) << text;
	}
	const testcmd::Result r =
	    run_mpcal("fit --accel-file " + a + " --gyro-file " + g +
	              " --accel-unit m/s2 --gyro-unit rad/s -o " + tmp("x.json"));
	EXPECT_EQ(r.code, 65) << r.out;
	EXPECT_NE(r.out.find(g + ":" + std::to_string(lines) +
	                     ": a sample with no counterpart in " + a + ", which ends at line " +
	                     std::to_string(lines - 1)),
	          std::string::npos)
	    << r.out;
	std::remove(a.c_str());
	std::remove(g.c_str());
}

TEST(Layouts, JitteredStampsAt97HzLoseNoPose)
{
	const std::string p = tmp("jitter.csv");
	double T = 0;
	write_jittered(p, mc39().s, &T);
	const testcmd::Result d = run_mpcal("detect " + p);
	ASSERT_EQ(d.code, 0) << d.out;
	// the rate from the median step: 1000 / 97.7 = 10.235 ms, within its sampling error
	const size_t at = d.out.find("median step ");
	ASSERT_NE(at, std::string::npos) << d.out;
	EXPECT_NEAR(std::atof(d.out.c_str() + at + 12), T, 0.03) << d.out;
	EXPECT_NE(d.out.find("jitter"), std::string::npos) << d.out;
	EXPECT_EQ(d.out.find("time gap"), std::string::npos) << d.out; // jitter is no gap
	fit_layout(p, "", 1.0, "jitter");
	std::remove(p.c_str());
}

TEST(Layouts, AFiveDegreePerSecondGyroBiasCostsNoPose)
{
	Series s = mc39().s;
	for (auto &g : s.gyr)
		g += Eigen::Vector3d(4.2, -2.6, 0.9); // 5.0 deg/s
	finish_series(s, 0.0);
	const Detection d = detect(s, DetectOptions{});
	EXPECT_EQ(d.kept_static(), 39u);
	EXPECT_EQ(d.kept_rotation(), 0u);
	EXPECT_NEAR(d.gyro_bias[0], 4.2 + emu::gyro_truth(*mc39().sc)[0], 0.2);
	// without the bias removed the rests straddle the threshold
	size_t over = 0;
	for (const auto &iv : d.intervals)
		over += iv.kept && iv.gyr_mean.norm() > 5.0;
	EXPECT_GT(over, 0u);
	// and through the command line, with nothing left out
	const std::string p = tmp("bias5.csv");
	{
		Out o(p);
		o.put("t,ax,ay,az,gx,gy,gz\n");
		for (size_t i = 0; i < s.size(); ++i)
			o.put("%.6f,%.7f,%.7f,%.7f,%.6f,%.6f,%.6f\n", s.t[i], s.acc[i][0],
			      s.acc[i][1], s.acc[i][2], s.gyr[i][0], s.gyr[i][1], s.gyr[i][2]);
	}
	const std::string out = tmp("bias5.json");
	const testcmd::Result r = run_mpcal("fit " + p + kSite + " -o " + out);
	ASSERT_EQ(r.code, 0) << r.out;
	EXPECT_NE(r.out.find("39 static poses"), std::string::npos) << r.out;
	EXPECT_EQ(r.out.find("left out"), std::string::npos) << r.out;
	expect_truth(out, 1.0, "bias5");
	std::remove(p.c_str());
	std::remove(out.c_str());
}

TEST(Layouts, TwoSecondFacesAreFound)
{
	// imucal's Ferraris procedure: the six faces, two of them held for only 2 s.
	const std::string scn = tmp("faces.scn");
	std::ofstream(scn) << "mpcal-scenario 1\nname faces\nsite 39.36 200\n"
	                      "register SMPL_PRD 0x07\nrest 10\n"
	                      "pose    0   0 0 2 move=3\n"
	                      "pose  180   0 0 6 move=3\n"
	                      "pose    0 -90 0 6 move=3\n"
	                      "pose    0  90 0 2 move=3\n"
	                      "pose   90   0 0 6 move=3\n"
	                      "pose  -90   0 0 6 move=3\nrest 2\n";
	auto sc = emu::load(scn);
	Series s = emu::run(*sc, 3);
	finish_series(s, 0.0);
	const Detection d = detect(s, DetectOptions{});
	// the rest and the first face share an orientation: one interval
	EXPECT_EQ(d.kept_static(), 6u);
	std::remove(scn.c_str());
}

TEST(Layouts, MalformedExportLinesAreNamedByFileAndLine)
{
	const std::string p = tmp("bad_ros1.csv");
	write_ros1(p, mc39().s);
	std::string text;
	{
		std::ifstream in(p);
		text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
	}
	// line 101: an acceleration that is not a number
	size_t at = 0;
	for (int k = 0; k < 100; ++k)
		at = text.find('\n', at) + 1;
	const size_t end = text.find('\n', at);
	size_t comma = end;
	for (int k = 0; k < 12; ++k) // field 30 of 41: linear_acceleration.x
		comma = text.rfind(',', comma - 1);
	text.replace(comma + 1, text.find(',', comma + 1) - comma - 1, "9.8x");
	std::ofstream(p) << text;
	const testcmd::Result r = run_mpcal("detect " + p + " --accel-unit m/s2 --gyro-unit rad/s");
	EXPECT_EQ(r.code, 65) << r.out;
	EXPECT_NE(r.out.find(p + ":101: field 30 is not a number: '9.8x'"), std::string::npos)
	    << r.out;
	// a header with no accelerometer is named with what it holds
	std::ofstream(p) << "stamp,foo_x,foo_y,foo_z\n1,2,3,4\n";
	const testcmd::Result h = run_mpcal("detect " + p);
	EXPECT_EQ(h.code, 65) << h.out;
	EXPECT_NE(h.out.find(p + ":1: header: no accelerometer x, y, z columns"), std::string::npos)
	    << h.out;
	EXPECT_NE(h.out.find("'foo_x'"), std::string::npos) << h.out;
	std::remove(p.c_str());
}

TEST(Layouts, ALeftOutIntervalIsListedWithItsReasonAndWarned)
{
	// A threshold so low that the rests count as turning: every pose a rotation segment
	// of an accelerometer-only fit, listed and warned about, never silently lost.
	const std::string p = tmp("left_out.csv");
	{
		const Series &s = mc39().s;
		Out o(p);
		o.put("t,ax,ay,az,gx,gy,gz\n");
		for (size_t i = 0; i < s.size(); ++i)
			o.put("%.6f,%.7f,%.7f,%.7f,%.6f,%.6f,%.6f\n", s.t[i], s.acc[i][0],
			      s.acc[i][1], s.acc[i][2], s.gyr[i][0], s.gyr[i][1], s.gyr[i][2]);
	}
	const testcmd::Result r =
	    run_mpcal("fit " + p + " --rotation-threshold 0.001" + kSite + " -o " + tmp("lo.json"));
	EXPECT_NE(r.out.find("still intervals left out of the static poses:"), std::string::npos)
	    << r.out;
	EXPECT_NE(r.out.find("a rotation segment (|w - bias|"), std::string::npos) << r.out;
	EXPECT_NE(r.out.find("mpcal: warning: "), std::string::npos) << r.out;
	std::remove(p.c_str());
}

TEST(Layouts, NoiseAnchorFromTheDensitiesGivenOrTheRest)
{
	Series s = mc39().s;
	finish_series(s, 0.0);
	const Detection rest = detect(s, DetectOptions{});
	EXPECT_NE(rest.reference.find("measured initial rest"), std::string::npos)
	    << rest.reference;
	DetectOptions o;
	o.accel_density = 1e-3;
	o.gyro_density = 0.02;
	const Detection given = detect(s, o);
	EXPECT_NE(given.reference.find("given"), std::string::npos) << given.reference;
	EXPECT_NEAR(given.accel_ref_std[0], 1e-3 * std::sqrt(s.rate_hz / 2.0), 1e-12);
	// an adisd stream is an ADIS16350: the data sheet
	s.sensor = "ADIS16350";
	const Detection ds = detect(s, DetectOptions{});
	EXPECT_NE(ds.reference.find("data sheet"), std::string::npos) << ds.reference;
	EXPECT_EQ(ds.kept_static(), 39u);
	EXPECT_EQ(rest.kept_static(), 39u);
}

TEST(Layouts, ColumnsTakeTheHeadersAxisNames)
{
	// one table for both: what a header may call an axis, --columns takes too
	const ColumnLayout L = parse_columns(
	    "t,linear_acceleration.x,Acc_Y,accel-z,gyr_x,_,angular_velocity.z,skip,temp,GyroY");
	EXPECT_EQ(L.idx[static_cast<int>(Column::T)], 0);
	EXPECT_EQ(L.idx[static_cast<int>(Column::AX)], 1);
	EXPECT_EQ(L.idx[static_cast<int>(Column::AY)], 2);
	EXPECT_EQ(L.idx[static_cast<int>(Column::AZ)], 3);
	EXPECT_EQ(L.idx[static_cast<int>(Column::GX)], 4);
	EXPECT_EQ(L.idx[static_cast<int>(Column::GZ)], 6);
	EXPECT_EQ(L.idx[static_cast<int>(Column::TEMP)], 8);
	EXPECT_EQ(L.idx[static_cast<int>(Column::GY)], 9);
	EXPECT_THROW(parse_columns("t,ax,ay,az,acceleration_w"), UsageError);
}
