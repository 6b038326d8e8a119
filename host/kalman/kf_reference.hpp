// Double-precision reference of the paper's static-case Kalman filter
// (Artese & Trecroci, eq. 13-15), written out in the full 9-state form so that
// it is an independent check of the block structure the firmware exploits.
//
// State x = [p_x p_y p_z  v_x v_y v_z  a_x a_y a_z] (the paper's order: three
// positions, three velocities, three accelerations), SI units (m, m/s, m/s^2).
//   Phi = [[I, dt I, 0], [0, I, dt I], [0, 0, I]]   exactly eq. 13 (no dt^2/2)
//   H   = [0 0 I]                                   eq. 15, 3x9
//   Q   = diag(0, 0, q I)   random walk of the acceleration (eq. 13's epsilon)
//   R   = r I               white sensor noise per sample
// One step: predict x = Phi x, P = Phi P Phi^T + Q; update with the 3x3
// innovation covariance S = H P H^T + R, K = P H^T S^-1, x += K (z - H x),
// P = (I - K H) P (I - K H)^T + K R K^T (Joseph form).
#ifndef MPCAL_HOST_KF_REFERENCE_HPP
#define MPCAL_HOST_KF_REFERENCE_HPP

#include <Eigen/Dense>

#include <stdexcept>

namespace mpcal::kf
{

using Vector9d = Eigen::Matrix<double, 9, 1>;
using Matrix9d = Eigen::Matrix<double, 9, 9>;
using Matrix93d = Eigen::Matrix<double, 9, 3>;
using Matrix39d = Eigen::Matrix<double, 3, 9>;

// Noise and start values, per sample (they depend on dt; see datasheet_config).
struct KfConfig {
	double r = 0.0;      // measurement noise variance, (m/s^2)^2
	double q = 0.0;      // acceleration random-walk variance per step, (m/s^2)^2
	double p0_pos = 0.0; // initial variances; the state starts at zero
	double p0_vel = 0.0;
	double p0_acc = 0.0;
};

// The data-sheet design, the same numbers as kf_design_default() of the firmware:
//   r = (1.85 mg/sqrt(Hz))^2 * bandwidth_hz            (350 Hz: 34.6 mg rms)
//   q = (0.7 mg)^2 / tau_s * dt                        (bias instability as a
//                                                        random walk over tau_s)
//   sigma0 = 1 mm, 1 mm/s, 1 g.
KfConfig datasheet_config(double dt, double bandwidth_hz = 350.0, double tau_s = 100.0);

// Throws std::invalid_argument for dt <= 0, r <= 0, q < 0, negative or
// non-finite start variances.
void validate(const KfConfig &c, double dt);

struct KfModel {
	Matrix9d Phi;
	Matrix39d H;
	Matrix9d Q;
	Eigen::Matrix3d R;
};
KfModel make_model(const KfConfig &c, double dt);

class KfReference
{
      public:
	KfReference(const KfConfig &c, double dt);
	// One sample z (m/s^2, the three axes).
	void step(const Eigen::Vector3d &z);
	const Vector9d &x() const
	{
		return x_;
	}
	const Matrix9d &P() const
	{
		return P_;
	}
	const Matrix93d &K() const
	{
		return K_;
	}
	Eigen::Vector3d pos() const
	{
		return x_.segment<3>(0);
	}
	Eigen::Vector3d vel() const
	{
		return x_.segment<3>(3);
	}
	Eigen::Vector3d acc() const
	{
		return x_.segment<3>(6);
	}
	const KfModel &model() const
	{
		return m_;
	}

      private:
	KfModel m_;
	Vector9d x_;
	Matrix9d P_;
	Matrix93d K_;
};

// The same filter in block form: one 3x3 covariance [p v a] shared by the
// three axes (valid because R and Q are the same on every axis). Plain 3x3
// arithmetic with a general Phi and the Joseph update, no use of the structure
// of H beyond its being a selection: cheap enough for 17 million steps. The
// tests check it against KfReference. Header-only so that long tests compile it
// with optimisation.
class KfAxisReference
{
      public:
	KfAxisReference(const KfConfig &c, double dt) : r_(c.r), q_(c.q)
	{
		validate(c, dt);
		P_.setZero();
		P_(0, 0) = c.p0_pos;
		P_(1, 1) = c.p0_vel;
		P_(2, 2) = c.p0_acc;
		x_.setZero();
		K_.setZero();
		F_ << 1.0, dt, 0.0, 0.0, 1.0, dt, 0.0, 0.0, 1.0;
	}
	void step(const Eigen::Vector3d &z)
	{
		const Eigen::Matrix3d Pm = F_ * P_ * F_.transpose() +
		                           Eigen::Vector3d(0, 0, q_).asDiagonal().toDenseMatrix();
		const double s = Pm(2, 2) + r_;
		K_ = Pm.col(2) / s;
		Eigen::Matrix3d IKH = Eigen::Matrix3d::Identity();
		IKH.col(2) -= K_;
		P_ = IKH * Pm * IKH.transpose() + K_ * r_ * K_.transpose();
		for (int i = 0; i < 3; i++) {
			const Eigen::Vector3d xm = F_ * x_.col(i);
			x_.col(i) = xm + K_ * (z(i) - xm(2));
		}
	}
	// Column i is axis i: [p, v, a].
	const Eigen::Matrix3d &x() const
	{
		return x_;
	}
	const Eigen::Matrix3d &P() const
	{
		return P_;
	}
	const Eigen::Vector3d &K() const
	{
		return K_;
	}

      private:
	double r_, q_; // dt is in F_
	Eigen::Matrix3d F_, P_, x_;
	Eigen::Vector3d K_;
};

} // namespace mpcal::kf

#endif
