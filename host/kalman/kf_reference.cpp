// Full 9-state double reference; see kf_reference.hpp.
#include "kf_reference.hpp"

#include "mpcal/adis16350_regs.h"
#include "mpcal/physics.h"

#include <cmath>

namespace mpcal::kf
{

KfConfig datasheet_config(double dt, double bandwidth_hz, double tau_s)
{
	if (!(dt > 0.0) || !std::isfinite(dt) || !(bandwidth_hz > 0.0) || !(tau_s > 0.0))
		throw std::invalid_argument("kf: dt, bandwidth and tau must be positive");
	const double g = MPCAL_STANDARD_GRAVITY_MPS2;
	const double sigma_r = ADIS_ACCEL_NOISE_DENSITY_G_RTHZ * g * std::sqrt(bandwidth_hz);
	const double sigma_b = ADIS_ACCEL_BIAS_STABILITY_G * g;
	KfConfig c;
	c.r = sigma_r * sigma_r;
	c.q = sigma_b * sigma_b / tau_s * dt;
	c.p0_pos = 1e-3 * 1e-3;
	c.p0_vel = 1e-3 * 1e-3;
	c.p0_acc = g * g;
	return c;
}

void validate(const KfConfig &c, double dt)
{
	auto bad = [](double v) { return !std::isfinite(v) || v < 0.0; };
	if (!(dt > 0.0) || !std::isfinite(dt))
		throw std::invalid_argument("kf: the sample interval must be positive");
	if (!(c.r > 0.0) || !std::isfinite(c.r))
		throw std::invalid_argument("kf: the measurement variance r must be positive");
	if (bad(c.q) || bad(c.p0_pos) || bad(c.p0_vel) || bad(c.p0_acc))
		throw std::invalid_argument(
		    "kf: q and the start variances must be finite and >= 0");
}

KfModel make_model(const KfConfig &c, double dt)
{
	validate(c, dt);
	const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
	KfModel m;
	m.Phi.setIdentity();
	m.Phi.block<3, 3>(0, 3) = dt * I;
	m.Phi.block<3, 3>(3, 6) = dt * I;
	m.H.setZero();
	m.H.block<3, 3>(0, 6) = I;
	m.Q.setZero();
	m.Q.block<3, 3>(6, 6) = c.q * I;
	m.R = c.r * I;
	return m;
}

KfReference::KfReference(const KfConfig &c, double dt) : m_(make_model(c, dt))
{
	x_.setZero();
	P_.setZero();
	P_.diagonal() << c.p0_pos, c.p0_pos, c.p0_pos, c.p0_vel, c.p0_vel, c.p0_vel, c.p0_acc,
	    c.p0_acc, c.p0_acc;
	K_.setZero();
}

void KfReference::step(const Eigen::Vector3d &z)
{
	x_ = m_.Phi * x_;
	P_ = m_.Phi * P_ * m_.Phi.transpose() + m_.Q;
	const Eigen::Matrix3d S = m_.H * P_ * m_.H.transpose() + m_.R;
	// K = P H^T S^-1, i.e. S K^T = H P (S and P symmetric)
	K_ = S.ldlt().solve(m_.H * P_).transpose();
	x_ += K_ * (z - m_.H * x_);
	const Matrix9d IKH = Matrix9d::Identity() - K_ * m_.H;
	P_ = IKH * P_ * IKH.transpose() + K_ * m_.R * K_.transpose();
}

} // namespace mpcal::kf
