// The emulator's static9000 scenario (the paper's Section 3 run: the sensor's
// native 204.8 SPS, 46 s at rest) through the fixed-point filter and the
// double reference, and the paper's Figure 1-5 series written from it.
#include "kf_compare.hpp"
#include "kf_series.hpp"

#include "mpcal/adis16350_emu.h"
#include "mpcal/sample.h"

#include <gtest/gtest.h>

#include <fstream>
#include <string>
#include <vector>

namespace
{

std::vector<std::array<int32_t, 3>> emulate_static9000(uint64_t seed)
{
	const std::string path = std::string(MPCAL_SOURCE_DIR) + "/common/scenarios/static9000.scn";
	struct adis_emu_scenario *sc = nullptr;
	char err[256] = "";
	if (adis_emu_scenario_load(path.c_str(), &sc, err, sizeof err) != 0)
		throw std::runtime_error(std::string("static9000: ") + err);
	struct adis_emu *e = adis_emu_create(sc, seed);
	std::vector<std::array<int32_t, 3>> out;
	struct adis_emu_sample x;
	while (out.size() < 9000 && adis_emu_next_sample(e, &x) == 1) {
		std::array<int32_t, 3> a{};
		for (int k = 0; k < 3; k++) // datasheet-nominal, as adisd streams it
			a[k] =
			    mpcal_raw14(x.out[ADIS_EMU_OUT_XACCL + k]) * MPCAL_ACCEL_UNITS_PER_LSB;
		out.push_back(a);
	}
	adis_emu_destroy(e);
	adis_emu_scenario_free(sc);
	return out;
}

} // namespace

TEST(KfEmulator, Static9000FixedFollowsTheReference)
{
	const double dt = 1.0 / 204.8; // the sensor's own rate (SMPL_PRD 0x07)
	const auto in = emulate_static9000(3);
	ASSERT_EQ(in.size(), 9000u);
	const struct kf_params p = kft::default_params(dt);
	ASSERT_FALSE(HasFailure()) << "no parameters for dt " << dt;
	size_t t = 0;
	const auto st =
	    kft::compare_fixed_with_reference(p, dt, in.size(), [&] { return in[t++]; });
	st.print("emulator static9000");
	st.expect_follows_reference();
	EXPECT_LT(std::fabs(st.mean_acc_err()), 1e-3 * kft::kLsbSi);
}

TEST(KfEmulator, Static9000FigureSeries)
{
	const double dt = 1.0 / 204.8;
	const auto in = emulate_static9000(3);
	std::vector<Eigen::Vector3d> a;
	for (const auto &z : in)
		a.emplace_back(z[0] * kft::kUg, z[1] * kft::kUg, z[2] * kft::kUg);
	const auto s = mpcal::kf::run_kf_series(a, dt, mpcal::kf::datasheet_config(dt));
	// Figure 1/2: the filtered acceleration is far smoother than the raw one
	double raw_var = 0, kf_var = 0, mean_raw = 0;
	for (size_t i = 4000; i < a.size(); i++)
		mean_raw += a[i](2) / static_cast<double>(a.size() - 4000);
	for (size_t i = 4000; i < a.size(); i++) {
		raw_var += std::pow(a[i](2) - mean_raw, 2);
		kf_var += std::pow(s.kf_acc[i](2) - mean_raw, 2);
	}
	EXPECT_LT(kf_var, 0.01 * raw_var);
	// Figures 3-5: with gravity in the input both positions grow as a t^2 / 2
	const double T = static_cast<double>(a.size() - 1) * dt;
	EXPECT_NEAR(s.raw_pos.back()(2), 0.5 * mean_raw * T * T, 0.01 * 0.5 * mean_raw * T * T);
	EXPECT_NEAR(s.kf_pos.back()(2), s.raw_pos.back()(2), 0.01 * std::fabs(s.raw_pos.back()(2)));
	const std::string out = std::string(MPCAL_BINARY_DIR) + "/kf_static9000.csv";
	{
		std::ofstream os(out);
		mpcal::kf::write_kf_series_csv(os, s);
		ASSERT_TRUE(os.good());
	}
	std::ifstream is(out);
	size_t lines = 0;
	for (std::string l; std::getline(is, l);)
		lines++;
	EXPECT_EQ(lines, 9001u);
}
