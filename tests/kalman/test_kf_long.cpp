// 24 hours at 200 Hz (17.28 million samples) of a static sensor: the
// fixed-point filter against the double reference at every step. Label `long`.
#include "kf_compare.hpp"

#include <gtest/gtest.h>

TEST(KfFixedVsReferenceLong, Static24HoursAt200Hz)
{
	const double dt = 1.0 / 200.0;
	const uint64_t n = 24ull * 3600ull * 200ull;
	const struct kf_params p = kft::default_params(dt);
	ASSERT_FALSE(HasFailure()) << "no parameters for dt " << dt;
	kft::StaticSensor sensor(24);
	const auto st = kft::compare_fixed_with_reference(p, dt, n, [&] { return sensor.next(); });
	st.print("static 24 h");
	EXPECT_EQ(st.n, n);
	st.expect_follows_reference();
	// no drift: the mean acceleration error is below 1e-4 LSB (its rms is ~1e-5 LSB)
	EXPECT_LT(std::fabs(st.mean_acc_err()), 1e-4 * kft::kLsbSi);
}
