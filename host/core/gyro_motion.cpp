#include "core/gyro_motion.hpp"

#include "core/errors.hpp"
#include "core/fit.hpp"
#include "core/model.hpp"
#include "core/quote.hpp"

#include "mpcal/physics.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fast_float/fast_float.h>
#include <map>
#include <system_error>

namespace mpcal
{

const std::array<const char *, kMotionParamsG> kMotionParamNames = {
    "bx",       "by",       "bz",   "sx",   "sy",   "sz",   "theta_yz",
    "theta_zx", "theta_zy", "u_xy", "u_xz", "u_yz", "g_xx", "g_xy",
    "g_xz",     "g_yx",     "g_yy", "g_yz", "g_zx", "g_zy", "g_zz"};

const char *gyro_method_name(GyroMethod m)
{
	switch (m) {
	case GyroMethod::Plate:
		return "plate";
	case GyroMethod::Poses:
		return "poses";
	case GyroMethod::Turns:
		return "turns";
	}
	return "?";
}

GyroMethod parse_gyro_method(const std::string &s)
{
	if (s == "plate")
		return GyroMethod::Plate;
	if (s == "poses")
		return GyroMethod::Poses;
	if (s == "turns")
		return GyroMethod::Turns;
	throw UsageError("--gyro-method must be plate, poses or turns (got '" + s + "')");
}

GSensitivity parse_g_sensitivity(const std::string &s)
{
	if (s == "auto")
		return GSensitivity::Auto;
	if (s == "on")
		return GSensitivity::On;
	if (s == "off")
		return GSensitivity::Off;
	throw UsageError("--gyro-g-sensitivity must be auto, on or off (got '" + s + "')");
}

Eigen::Vector3d wander_mean_covariance(const TriadNoise &t, const std::pair<double, double> &x,
                                       const std::pair<double, double> &y)
{
	Eigen::Vector3d c;
	for (int a = 0; a < 3; ++a) {
		AxisNoise ax = t.axis[a];
		const double rw = ax.has_random_walk() ? ax.random_walk : 0.0;
		ax.white = ax.random_walk = NAN;
		if (x == y)
			c[a] = dwell_mean_variance(ax, x.first, x.second) +
			       rw * rw * (x.second - x.first) / 3.0;
		else if (x.second <= y.first)
			c[a] = dwell_mean_covariance(ax, x.first, x.second, y.first, y.second);
		else
			c[a] = dwell_mean_covariance(ax, y.first, y.second, x.first, x.second);
	}
	return c;
}

namespace
{

using Eigen::Matrix3d;
using Eigen::MatrixXd;
using Eigen::Vector3d;
using Eigen::VectorXd;
using Mat39 = Eigen::Matrix<double, 3, 9>;

// K's entry moved by parameter 3 + j (sx .. u_yz) and the sign it enters with.
struct KEntry {
	int r, c;
	double sign;
};
constexpr KEntry kK[9] = {{0, 0, 1},  {1, 1, 1}, {2, 2, 1}, {1, 0, -1}, {2, 0, 1},
                          {2, 1, -1}, {0, 1, 1}, {0, 2, 1}, {1, 2, 1}};

Matrix3d skew(const Vector3d &v)
{
	Matrix3d m;
	m << 0, -v[2], v[1], v[2], 0, -v[0], -v[1], v[0], 0;
	return m;
}

// exp([th]x) (Rodrigues) and the right Jacobian of the exponential map.
void exp_and_jacobian(const Vector3d &th, Matrix3d &R, Matrix3d *Jr)
{
	const double a2 = th.squaredNorm(), a = std::sqrt(a2);
	const Matrix3d S = skew(th), S2 = S * S;
	double s1, s2, j1, j2;
	if (a < 1e-6) {
		s1 = 1.0 - a2 / 6.0;
		s2 = 0.5 - a2 / 24.0;
		j1 = 0.5 - a2 / 24.0;
		j2 = 1.0 / 6.0 - a2 / 120.0;
	} else {
		s1 = std::sin(a) / a;
		s2 = (1.0 - std::cos(a)) / a2;
		j1 = s2;
		j2 = (a - std::sin(a)) / (a2 * a);
	}
	R = Matrix3d::Identity() + s1 * S + s2 * S2;
	if (Jr)
		*Jr = Matrix3d::Identity() - j1 * S + j2 * S2;
}

// Two unit vectors across u.
Eigen::Matrix<double, 3, 2> tangent_basis(const Vector3d &u)
{
	Vector3d a = std::fabs(u[0]) < 0.9 ? Vector3d::UnitX() : Vector3d::UnitY();
	const Vector3d e1 = (a - u * u.dot(a)).normalized();
	Eigen::Matrix<double, 3, 2> E;
	E.col(0) = e1;
	E.col(1) = u.cross(e1);
	return E;
}

struct Rest {
	Vector3d f, u, g; // calibrated accelerometer mean, its direction, gyro mean
	Matrix3d cov_u, gcov;
	Matrix3d du_dl; // the direction's derivative by the raw accelerometer mean
	Mat39 du_dpa, df_dpa;
	double t0 = 0, t1 = 0;
	double q = 0; // angle variance rate of the gyro's white noise, rad^2/s (per axis)
	size_t number = 0;
	double temp = NAN, dT = 0; // mean temperature (C), and minus the reference
	// The rests a session's usable motions link share one heading: chain numbers them,
	// C0 is the attitude (this rest's frame to the chain's first rest's frame).
	int chain = 0;
	Matrix3d C0 = Matrix3d::Identity();
};

// A motion between two rests of one chain, turn or not: it carries the heading on.
struct Link {
	const Motion *m = nullptr;
	size_t a = 0, b = 0;
};

struct MotionRef {
	const Motion *m = nullptr;
	size_t i0 = 0, i1 = 0; // the samples [i0, i1) of the motion integrated
	size_t a = 0, b = 0;   // rests
	std::string label;
	double T = 0, sign = 1;
	double temp = NAN, dT = 0; // its rests' mean temperature (C), and minus the reference
};

// The accelerometer calibration's f = M^-1 (l - b) and its derivative by the nine
// accelerometer parameters.
void calibrated_direction(const Vec9 &pa, const Vector3d &l, const Matrix3d &lcov, Rest &r)
{
	const Matrix3d M = model_matrix(pa), Mi = M.inverse();
	r.f = calibrate(pa, l);
	const double n = r.f.norm();
	r.u = r.f / n;
	const Matrix3d P = (Matrix3d::Identity() - r.u * r.u.transpose()) / n;
	r.du_dl = P * Mi;
	r.cov_u = r.du_dl * lcov * r.du_dl.transpose();
	r.df_dpa.leftCols<3>() = -Mi;
	// the accelerometer's M entries: sx, sy, sz, theta_yz, theta_zx, theta_zy
	for (int j = 0; j < 6; ++j) {
		Matrix3d E = Matrix3d::Zero();
		E(kK[j].r, kK[j].c) = kK[j].sign;
		r.df_dpa.col(3 + j) = -Mi * E * r.f;
	}
	r.du_dpa = P * r.df_dpa;
}

struct Problem {
	explicit Problem(const MotionCalOptions &opt) : o(opt)
	{
	}
	const MotionCalOptions &o;
	Vec9 pa = Vec9::Zero();
	Mat9 cov_a = Mat9::Zero();
	// The accelerometer's bias wander (its input unit): it tilts every rest's up direction,
	// correlated over the session, and a turn's or a motion's residual with it.
	std::optional<TriadNoise> accel_wander;
	std::vector<Rest> rests;
	std::vector<MotionRef> motions;
	std::vector<Link> links;
	// The Earth rate's horizontal part, heading unknown: two parameters per chain after
	// the gyro's n (its components across the chain's first up direction, gyro unit),
	// when the latitude is known.
	std::vector<Eigen::Matrix<double, 3, 2>> chain_basis;
	int nh = 0;
	// The scale's temperature coefficients: nt = 3 x order columns after the Earth
	// rate's, ks of x y z then ks2.
	int nt = 0;
	int n = kMotionParams;
	bool g = false;
	double ur = 1;       // gyro unit to rad/s
	double earth_up = 0; // the Earth rate's vertical part, gyro unit
	double turn = 0;     // rad

	// rows: the residuals whitened, their Jacobian, their derivative by the
	// accelerometer's parameters; blocks: the row range of each motion
	VectorXd r;
	MatrixXd J, Ja;
	std::vector<std::pair<int, int>> blocks;
	int rest_rows() const
	{
		return 3 * static_cast<int>(rests.size());
	}
	int motion_dim() const
	{
		return o.method == GyroMethod::Turns ? 3 : 2;
	}
	int rows() const
	{
		return rest_rows() + motion_dim() * static_cast<int>(motions.size());
	}
	int cols() const
	{
		return n + nh + nt;
	}
	int tempco_col(int order, int axis) const
	{
		return n + nh + 3 * (order - 1) + axis;
	}

	// The parameters with the scales at the temperature dT from the reference: the
	// coefficients enter K's diagonal as the scales do.
	VectorXd at_temperature(const VectorXd &p, double dT) const
	{
		if (!nt)
			return p;
		VectorXd q = p;
		for (int k = 1; 3 * k <= nt; ++k)
			for (int a = 0; a < 3; ++a)
				q[3 + a] += p[tempco_col(k, a)] * std::pow(dT, k);
		return q;
	}
	// The coefficients' Jacobian columns of the rows [row, row + len) of a block at
	// dT: the scale's columns times dT^k.
	void tempco_columns(MatrixXd &Jr, int row, int len, double dT) const
	{
		for (int k = 1; 3 * k <= nt; ++k)
			for (int a = 0; a < 3; ++a)
				Jr.block(row, tempco_col(k, a), len, 1) =
				    std::pow(dT, k) * Jr.block(row, 3 + a, len, 1);
	}

	// The horizontal Earth rate of chain c in a frame whose attitude to the chain's
	// first frame is C0, and its derivative by the chain's two parameters.
	Eigen::Matrix<double, 3, 2> earth_horizontal_basis(const Rest &R) const
	{
		return R.C0.transpose() * chain_basis[static_cast<size_t>(R.chain)];
	}
	Vector3d earth_horizontal(const Rest &R, const VectorXd &p) const
	{
		if (!nh)
			return Vector3d::Zero();
		return earth_horizontal_basis(R) * p.segment<2>(n + 2 * R.chain);
	}

	// Every chain's attitudes from the motions integrated with the parameters p (a
	// heading needs far less than the fit's accuracy: the Earth rate times the angle).
	void chain_attitudes(const VectorXd &p)
	{
		Matrix3d C, Mh;
		Vector3d Phi;
		MatrixXd S, Sphi;
		for (const Link &l : links) {
			MotionRef mr;
			mr.m = l.m;
			mr.i1 = l.m->samples.size();
			integrate(mr, p, C, Phi, S, Sphi, Mh);
			rests[l.b].C0 = rests[l.a].C0 * C;
		}
	}

	Matrix3d K(const VectorXd &p) const
	{
		return motion_gyro_matrix(p);
	}
	Matrix3d G(const VectorXd &p) const
	{
		Matrix3d m = Matrix3d::Zero();
		if (g)
			for (int k = 0; k < 9; ++k)
				m(k / 3, k % 3) = p[kMotionParams + k];
		return m;
	}

	// The calibrated accelerometer samples of each motion (for the g-sensitivity term):
	// they depend on the accelerometer's parameters only, fixed during the fit.
	std::map<const Motion *, std::vector<Vector3d>> motion_f;
	void calibrate_motion_accel(const std::vector<Detection> &dets)
	{
		motion_f.clear();
		if (!g)
			return;
		for (const Detection &d : dets)
			for (const Motion &m : d.motions) {
				std::vector<Vector3d> &f = motion_f[&m];
				f.reserve(m.samples.size());
				for (const MotionSample &s : m.samples)
					f.push_back(
					    calibrate(pa, Vector3d(s.acc[0], s.acc[1], s.acc[2])));
			}
	}

	// Integrates the motion with the parameters p: the rotation C (end frame to start
	// frame), the plain integral Phi of the rates (rad), and their derivatives S (of
	// the rotation vector, in the start frame: C = C0 exp([C^T S dp]x)) and Sphi.
	// Mh: the sum of C^T dt, which takes a rate fixed in the start frame (the Earth's)
	// to its integral in the body frame. On interval i, d th_i / dp = -ur dt_i Ki
	// [I | E_j w_i | E_rc fm_i], and the rotation's derivative takes it through
	// A_i = C_i Jr_i (the turns' plain integral through I). Ki is the same on every
	// interval, so the pass sums only the 3 x 3 moments of A_i dt_i weighted by 1, by
	// each w_i component and by each fm_i component, and multiplies them by Ki's
	// columns once at the end.
	void integrate(const MotionRef &mr, const VectorXd &p, Matrix3d &C, Vector3d &Phi,
	               MatrixXd &S, MatrixXd &Sphi, Matrix3d &Mh) const
	{
		const Matrix3d Ki = K(p).inverse(), Gm = G(p);
		const Vector3d b = p.head<3>();
		const auto &smp = mr.m->samples;
		const bool turns = o.method == GyroMethod::Turns;
		C.setIdentity();
		Phi.setZero();
		Mh.setZero();
		const Vector3d *fs = g ? motion_f.at(mr.m).data() : nullptr;
		const auto raw = [&](size_t i, Vector3d &l, Vector3d &f) {
			l = Vector3d(smp[i].gyr[0], smp[i].gyr[1], smp[i].gyr[2]);
			f = g ? fs[i] : Vector3d::Zero();
		};
		Matrix3d m0 = Matrix3d::Zero(), mw[3], mf[3];
		for (int c = 0; c < 3; ++c) {
			mw[c].setZero();
			mf[c].setZero();
		}
		Vector3d l0, f0, l1, f1;
		raw(mr.i0, l0, f0);
		Matrix3d R, Jr, A;
		for (size_t i = mr.i0; i + 1 < mr.i1; ++i) {
			raw(i + 1, l1, f1);
			const double dt = smp[i + 1].t - smp[i].t;
			const Vector3d fm = 0.5 * (f0 + f1);
			const Vector3d m = 0.5 * (l0 + l1) - b - Gm * fm;
			const Vector3d w = Ki * m; // gyro unit
			const Vector3d th = w * (ur * dt);
			exp_and_jacobian(th, R, turns ? nullptr : &Jr);
			Mh += (0.5 * dt) * C.transpose();
			C = C * R;
			Mh += (0.5 * dt) * C.transpose();
			Phi += th;
			if (turns)
				A = Matrix3d::Identity() * dt;
			else
				A.noalias() = (C * Jr) * dt;
			m0 += A;
			for (int c = 0; c < 3; ++c)
				mw[c] += A * w[c];
			if (g)
				for (int c = 0; c < 3; ++c)
					mf[c] += A * fm[c];
			l0 = l1;
			f0 = f1;
		}
		// only the derivative the method's residual uses
		S.setZero(3, n);
		Sphi.setZero(3, n);
		MatrixXd &T = turns ? Sphi : S;
		T.leftCols<3>() = (-ur) * m0 * Ki;
		for (int j = 0; j < 9; ++j)
			T.col(3 + j) = (kK[j].sign * -ur) * (mw[kK[j].c] * Ki.col(kK[j].r));
		if (g)
			for (int q = 0; q < 9; ++q)
				T.col(kMotionParams + q) = (-ur) * (mf[q % 3] * Ki.col(q / 3));
	}

	// The covariance of the gyro's wander means over two spans of time, per axis.
	Vector3d wander_cov(const std::pair<double, double> &x,
	                    const std::pair<double, double> &y) const
	{
		return wander_mean_covariance(*o.wander, x, y);
	}

	// The residuals, their Jacobian and covariance, then whitened together: a rest's
	// direction noise enters both motions next to it (and a turn's), and the bias
	// wander every rest and motion, correlated over the session as the noise model
	// says; both would be counted twice if each block were whitened alone.
	void evaluate(const VectorXd &p, bool with_accel)
	{
		const int m = rows();
		VectorXd rr = VectorXd::Zero(m);
		MatrixXd Jr = MatrixXd::Zero(m, cols()), Jar;
		if (with_accel)
			Jar.setZero(m, 9);
		MatrixXd cov = MatrixXd::Zero(m, m);
		blocks.clear();
		// every block: its rows, its span of time, and its sensitivity to the rests'
		// up directions (rest, matrix)
		struct Block {
			int row, len;
			std::pair<double, double> span;
			std::vector<std::pair<size_t, MatrixXd>> dir;
		};
		std::vector<Block> all;
		const Matrix3d Kp = K(p), Gm = G(p);
		const Vector3d b = p.head<3>();
		int row = 0;
		for (const Rest &R : rests) {
			const Vector3d e = earth_up * R.u + earth_horizontal(R, p);
			const Matrix3d KR = nt ? K(at_temperature(p, R.dT)) : Kp;
			rr.segment<3>(row) = R.g - b - Gm * R.f - KR * e;
			if (nh)
				Jr.block<3, 2>(row, n + 2 * R.chain) =
				    -KR * earth_horizontal_basis(R);
			Jr.block<3, 3>(row, 0) = -Matrix3d::Identity();
			for (int j = 0; j < 9; ++j)
				Jr(row + kK[j].r, 3 + j) = -kK[j].sign * e[kK[j].c];
			if (g)
				for (int k = 0; k < 9; ++k)
					Jr(row + k / 3, kMotionParams + k) = -R.f[k % 3];
			tempco_columns(Jr, row, 3, R.dT);
			if (with_accel)
				Jar.block<3, 9>(row, 0) = -Gm * R.df_dpa;
			cov.block<3, 3>(row, row) = R.gcov;
			all.push_back({row, 3, {R.t0, R.t1}, {}});
			row += 3;
		}
		Matrix3d C, Mh;
		Vector3d Phi;
		MatrixXd S, Sphi;
		for (const MotionRef &mr : motions) {
			const Rest &A = rests[mr.a], &B = rests[mr.b];
			integrate(mr, at_temperature(p, mr.dT), C, Phi, S, Sphi, Mh);
			const double q = 0.5 * (A.q + B.q) * mr.T;
			const std::pair<double, double> span = {mr.m->samples[mr.i0].t,
			                                        mr.m->samples[mr.i1 - 1].t};
			if (o.method == GyroMethod::Turns) {
				// the integrated rate holds the Earth's: its vertical part stays on
				// the turn's axis, the horizontal part turns with the unit
				rr.segment<3>(row) =
				    Phi - turn * mr.sign * A.u -
				    ur * (earth_up * mr.T * A.u + Mh * earth_horizontal(A, p));
				Jr.block(row, 0, 3, n) = Sphi;
				tempco_columns(Jr, row, 3, mr.dT);
				if (nh)
					Jr.block<3, 2>(row, n + 2 * A.chain) =
					    -ur * Mh * earth_horizontal_basis(A);
				if (with_accel)
					Jar.block<3, 9>(row, 0) = -(turn * mr.sign) * A.du_dpa;
				cov.block<3, 3>(row, row) = q * Matrix3d::Identity();
				all.push_back({row,
				               3,
				               span,
				               {{mr.a, -(turn * mr.sign) * Matrix3d::Identity()}}});
				blocks.emplace_back(row, 3);
				row += 3;
				continue;
			}
			const Vector3d v = C.transpose() * A.u;
			const Eigen::Matrix<double, 3, 2> E = tangent_basis(B.u);
			rr.segment<2>(row) = E.transpose() * (v - B.u);
			Jr.block(row, 0, 2, n) = E.transpose() * skew(v) * C.transpose() * S;
			tempco_columns(Jr, row, 2, mr.dT);
			if (with_accel)
				Jar.block<2, 9>(row, 0) =
				    E.transpose() * (C.transpose() * A.du_dpa - B.du_dpa);
			cov.block<2, 2>(row, row) = q * Eigen::Matrix2d::Identity();
			all.push_back(
			    {row,
			     2,
			     span,
			     {{mr.a, E.transpose() * C.transpose()}, {mr.b, -E.transpose()}}});
			blocks.emplace_back(row, 2);
			row += 2;
		}
		// the rests' direction noise, through every block that sees it
		std::vector<std::vector<std::pair<const Block *, const MatrixXd *>>> seen(
		    rests.size());
		for (const Block &bl : all)
			for (const auto &[rest, D] : bl.dir)
				seen[rest].emplace_back(&bl, &D);
		for (size_t k = 0; k < rests.size(); ++k)
			for (const auto &[bi, Di] : seen[k])
				for (const auto &[bj, Dj] : seen[k])
					cov.block(bi->row, bj->row, bi->len, bj->len) +=
					    *Di * rests[k].cov_u * Dj->transpose();
		// the accelerometer's wander: the rests' directions correlated, through every
		// block that sees them (a face's turns see its rests' tilts, and an up and a
		// down face's turns see them with opposite signs, so the wander between the
		// two does not cancel as the accelerometer's constant bias does)
		if (accel_wander)
			for (size_t k = 0; k < rests.size(); ++k)
				for (size_t j = 0; j < rests.size(); ++j) {
					if (seen[k].empty() || seen[j].empty())
						continue;
					const Vector3d c = wander_mean_covariance(
					    *accel_wander, {rests[k].t0, rests[k].t1},
					    {rests[j].t0, rests[j].t1});
					const Matrix3d U = rests[k].du_dl * c.asDiagonal() *
					                   rests[j].du_dl.transpose();
					for (const auto &[bi, Di] : seen[k])
						for (const auto &[bj, Dj] : seen[j])
							cov.block(bi->row, bj->row, bi->len,
							          bj->len) +=
							    *Di * U * Dj->transpose();
				}
		// the bias wander: a block moves by minus its bias derivative times the
		// wander's mean over its span
		if (o.wander)
			for (const Block &bi : all)
				for (const Block &bj : all) {
					const Vector3d c = wander_cov(bi.span, bj.span);
					cov.block(bi.row, bj.row, bi.len, bj.len) +=
					    Jr.block(bi.row, 0, bi.len, 3) * c.asDiagonal() *
					    Jr.block(bj.row, 0, bj.len, 3).transpose();
				}
		const Eigen::LLT<MatrixXd> llt(cov);
		r = llt.matrixL().solve(rr);
		J = llt.matrixL().solve(Jr);
		if (with_accel)
			Ja = llt.matrixL().solve(Jar);
	}
};

std::string fmt(double v, int prec)
{
	char b[64];
	std::snprintf(b, sizeof b, "%.*f", prec, v);
	return b;
}

// Which body axes the undetermined parameters need rotations about (those the
// motions hardly turned about, else the columns of K the parameters are in), and
// what else.
std::string missing_what(const std::vector<int> &bad, GyroMethod method, const Vector3d &turned)
{
	bool axis[3] = {false, false, false}, bias = false, gs = false, any_k = false;
	for (int k : bad) {
		if (k < 3)
			bias = true;
		else if (k < kMotionParams)
			axis[kK[k - 3].c] = any_k = true;
		else
			gs = true;
	}
	bool low[3], any_low = false;
	for (int a = 0; a < 3; ++a)
		any_low |= (low[a] = turned[a] < 0.2 * turned.maxCoeff());
	if (any_k && any_low)
		for (int a = 0; a < 3; ++a)
			axis[a] = low[a];
	std::string s, ax;
	for (int a = 0; a < 3; ++a)
		if (axis[a])
			ax += std::string(ax.empty() ? "" : " and ") + "xyz"[a];
	if (!ax.empty())
		s += method == GyroMethod::Turns
		         ? "add turns with " + ax + " vertical"
		         : "add rotations about " + ax +
		               " (with that axis not vertical) between the poses";
	if (bias)
		s += std::string(s.empty() ? "" : "; ") + "add static rests";
	if (gs)
		s += std::string(s.empty() ? "" : "; ") +
		     "add rests with gravity along more directions (or --gyro-g-sensitivity off)";
	return s;
}

// The rotations' temperatures and their reference; the scale's coefficients among the
// parameters when every rest used has a temperature and the rotations span some.
void setup_scale_tempco(Problem &P, const MotionCalOptions &o, MotionCalResult &res)
{
	if (o.temperature_order <= 0) {
		res.scale_tempco_note = "not fitted (no temperature model)";
		return;
	}
	double tmin = INFINITY, tmax = -INFINITY, sum = 0;
	size_t with = 0;
	for (const MotionRef &mr : P.motions)
		if (std::isfinite(mr.temp)) {
			tmin = std::min(tmin, mr.temp);
			tmax = std::max(tmax, mr.temp);
			sum += mr.temp;
			++with;
		}
	if (with < P.motions.size() || with == 0) {
		res.scale_tempco_note = "not fitted: " + std::to_string(P.motions.size() - with) +
		                        " of the rotations have a rest without a temperature";
		return;
	}
	res.rotation_tmin = tmin;
	res.rotation_tmax = tmax;
	res.reference_c = std::isfinite(o.reference_c)
	                      ? o.reference_c
	                      : std::round(10.0 * sum / static_cast<double>(with)) / 10.0;
	for (MotionRef &mr : P.motions)
		mr.dT = mr.temp - res.reference_c;
	for (Rest &R : P.rests)
		R.dT = std::isfinite(R.temp) ? R.temp - res.reference_c : 0.0;
	// below this the coefficient's column is the scale's times a constant: no fit can
	// tell them apart
	constexpr double kMinSpanC = 0.1;
	if (tmax - tmin < kMinSpanC) {
		res.scale_tempco_note = "not fitted: the rotations span " + fmt(tmax - tmin, 2) +
		                        " C (" + fmt(tmin, 2) + " to " + fmt(tmax, 2) + " C)";
		return;
	}
	P.nt = 3 * std::min(o.temperature_order, 2);
}

// The observability rule: the coefficients' formal sigma from the Jacobian at the
// starting values (the rotations' geometry sets it, hardly the parameters); beyond
// max_scale_tempco_sigma they are left out, saying the span that would do (the sigma
// falls as 1/span^order for rotations spread the same way; a tenth more than that).
void check_scale_tempco_sigma(Problem &P, const MotionCalOptions &o, VectorXd &p,
                              MotionCalResult &res)
{
	if (P.nh)
		P.chain_attitudes(p);
	P.evaluate(p, false);
	const MatrixXd A = P.J.transpose() * P.J;
	const MatrixXd Ai = A.ldlt().solve(MatrixXd::Identity(A.rows(), A.cols()));
	const int order = P.nt / 3;
	double worst = 0;
	for (int k = 1; k <= order; ++k)
		for (int a = 0; a < 3; ++a) {
			const double v = Ai(P.tempco_col(k, a), P.tempco_col(k, a));
			worst =
			    std::max(worst, std::isfinite(v) && v >= 0 ? std::sqrt(v) : INFINITY);
		}
	const double span = res.rotation_tmax - res.rotation_tmin;
	if (o.max_scale_tempco_sigma > 0 && !(worst <= o.max_scale_tempco_sigma)) {
		const double need =
		    std::isfinite(worst)
		        ? 1.1 * span * std::pow(worst / o.max_scale_tempco_sigma, 1.0 / order)
		        : INFINITY;
		char b[400];
		std::snprintf(b, sizeof b,
		              "not fitted: the rotations span %.2f C (%.2f to %.2f C), a scale "
		              "coefficient's sigma would be %.3g per C%s, more than "
		              "--max-gyro-scale-tempco-sigma %.3g; rotations spread over about "
		              "%.1f C are needed (or more of them)",
		              span, res.rotation_tmin, res.rotation_tmax, worst,
		              order == 2 ? " (per C^2 for ks2)" : "", o.max_scale_tempco_sigma,
		              std::max(need, span));
		res.scale_tempco_note = b;
		P.nt = 0;
		p.conservativeResize(P.cols());
		return;
	}
	res.scale_tempco_order = order;
	char b[200];
	std::snprintf(b, sizeof b, "fitted: the rotations span %.2f C (%.2f to %.2f C)", span,
	              res.rotation_tmin, res.rotation_tmax);
	res.scale_tempco_note = b;
}

} // namespace

std::vector<TurnInterval> parse_turn_intervals(const std::string &text, const std::string &source,
                                               size_t inputs)
{
	std::vector<TurnInterval> v;
	size_t line_no = 0, pos = 0;
	while (pos < text.size()) {
		size_t end = text.find('\n', pos);
		if (end == std::string::npos)
			end = text.size();
		std::string line = text.substr(pos, end - pos);
		pos = end + 1;
		++line_no;
		line = line.substr(0, line.find('#'));
		const std::string at = source + ":" + std::to_string(line_no) + ": ";
		std::vector<double> num;
		const auto sep = [](char c) {
			return std::isspace(static_cast<unsigned char>(c)) || c == ',';
		};
		const char *p = line.data(), *e = line.data() + line.size();
		while (p < e) {
			if (sep(*p)) {
				++p;
				continue;
			}
			double x = 0;
			const auto r = fast_float::from_chars(p, e, x);
			if (r.ec != std::errc() || !std::isfinite(x) || (r.ptr < e && !sep(*r.ptr)))
				throw UsageError(
				    at + "not a number: '" +
				    quote(std::string_view(
				        p, static_cast<size_t>(std::find_if(p, e, sep) - p))) +
				    "'");
			num.push_back(x);
			p = r.ptr;
		}
		if (num.empty())
			continue;
		TurnInterval t;
		if (num.size() == 2) {
			if (inputs > 1)
				throw UsageError(
				    at + "with " + std::to_string(inputs) +
				    " inputs a turn is INPUT START END (INPUT 1 for the "
				    "first)");
			t.t0 = num[0];
			t.t1 = num[1];
		} else if (num.size() == 3) {
			if (!(num[0] >= 1 && num[0] <= static_cast<double>(inputs) &&
			      num[0] == std::floor(num[0])))
				throw UsageError(at + "the input's number must be 1 to " +
				                 std::to_string(inputs));
			t.input = static_cast<size_t>(num[0]) - 1;
			t.t0 = num[1];
			t.t1 = num[2];
		} else
			throw UsageError(at + "a turn is START END or INPUT START END (seconds)");
		v.push_back(t);
	}
	if (v.empty())
		throw UsageError(source + ": no turns (one a line: START END in seconds)");
	return v;
}

Matrix3d motion_gyro_matrix(const VectorXd &p)
{
	Matrix3d K = Matrix3d::Identity();
	for (int j = 0; j < 9; ++j)
		K(kK[j].r, kK[j].c) += kK[j].sign * p[3 + j];
	return K;
}

Matrix3d integrate_attitude(const std::vector<double> &t, const std::vector<Vector3d> &w)
{
	Matrix3d C = Matrix3d::Identity(), R;
	for (size_t i = 0; i + 1 < t.size() && i + 1 < w.size(); ++i) {
		exp_and_jacobian(0.5 * (w[i] + w[i + 1]) * (t[i + 1] - t[i]), R, nullptr);
		C = C * R;
	}
	return C;
}

Vec9 MotionCalResult::eq1() const
{
	return p.head<9>();
}
Mat9 MotionCalResult::eq1_cov() const
{
	return cov.topLeftCorner<9, 9>();
}
Vector3d MotionCalResult::upper() const
{
	return p.segment<3>(9);
}
Vector3d MotionCalResult::upper_sigma() const
{
	return sigma.segment<3>(9);
}
Vector3d MotionCalResult::upper_sigma_jackknife() const
{
	return sigma_jackknife.segment<3>(9);
}
Matrix3d MotionCalResult::g_matrix() const
{
	Matrix3d m = Matrix3d::Zero();
	if (g_fitted)
		for (int k = 0; k < 9; ++k)
			m(k / 3, k % 3) = p[kMotionParams + k];
	return m;
}

MotionCalResult calibrate_gyro_motions(const std::vector<Detection> &dets,
                                       const AccelCalResult &accel, const MotionCalOptions &o)
{
	if (o.method == GyroMethod::Plate)
		throw UsageError("calibrate_gyro_motions: the plate method is calibrate_gyroscope");
	if (o.method == GyroMethod::Turns && !(o.turn_angle_deg > 0))
		throw UsageError("--gyro-method turns needs the known angle of the turns: "
		                 "--turn-angle DEG (e.g. 360)");
	Problem P(o);
	P.pa = accel.fit.p;
	P.cov_a = accel.fit.cov;
	if (accel.wander.wanders())
		P.accel_wander = accel.wander;
	P.ur = o.unit == GyroUnit::DPS ? MPCAL_DEG2RAD : 1.0;
	if (o.latitude_deg)
		P.earth_up =
		    MPCAL_EARTH_RATE_RADPS * std::sin(*o.latitude_deg * MPCAL_DEG2RAD) / P.ur;
	P.turn = o.turn_angle_deg * MPCAL_DEG2RAD;
	MotionCalResult res;
	res.method = o.method;

	// the rests: every kept static pose of every input
	size_t number = 0;
	std::vector<std::vector<long>> rest_of(dets.size());
	for (size_t d = 0; d < dets.size(); ++d) {
		rest_of[d].assign(dets[d].intervals.size(), -1);
		for (size_t i = 0; i < dets[d].intervals.size(); ++i) {
			const Interval &iv = dets[d].intervals[i];
			if (!iv.kept || iv.kind != IntervalKind::Static)
				continue;
			++number;
			if (!iv.gyr_mean.allFinite())
				continue;
			Rest R;
			calibrated_direction(P.pa, iv.acc_mean, iv.acc_cov, R);
			R.g = iv.gyr_mean;
			R.gcov = iv.gyr_cov;
			R.t0 = iv.t0;
			R.t1 = iv.t1;
			R.number = number;
			R.temp = iv.temp_mean;
			R.q = R.gcov.trace() / 3.0 * (iv.t1 - iv.t0) * P.ur * P.ur;
			rest_of[d][i] = static_cast<long>(P.rests.size());
			P.rests.push_back(R);
		}
	}
	res.rests = P.rests.size();
	if (P.rests.size() < 2)
		throw FitError("the gyro from the motions needs static poses with motions between "
		               "them; found " +
		               std::to_string(P.rests.size()) + " poses with gyro data");

	// the gyro bias of the nominal unit, for finding turns and the axes turned about
	Vector3d b0 = Vector3d::Zero();
	for (const Rest &R : P.rests)
		b0 += R.g / static_cast<double>(P.rests.size());
	Vector3d turned = Vector3d::Zero(); // rad about each axis, nominal
	// A motion's samples [i0, i1) as a motion or turn of the fit, or listed as not used.
	const auto take = [&](const std::string &label, const Motion &m, size_t a, size_t b,
	                      size_t i0, size_t i1) {
		MotionRef mr;
		mr.m = &m;
		mr.i0 = i0;
		mr.i1 = i1;
		mr.a = a;
		mr.b = b;
		mr.T = m.samples[i1 - 1].t - m.samples[i0].t;
		mr.temp = 0.5 * (P.rests[a].temp + P.rests[b].temp);
		Vector3d phi = Vector3d::Zero();
		for (size_t i = i0; i + 1 < i1; ++i)
			for (int k = 0; k < 3; ++k)
				phi[k] += (0.5 * (m.samples[i].gyr[k] + m.samples[i + 1].gyr[k]) -
				           b0[k]) *
				          P.ur * (m.samples[i + 1].t - m.samples[i].t);
		if (o.method == GyroMethod::Turns) {
			const Vector3d &u = P.rests[mr.a].u;
			const double ang = phi.norm();
			if (std::fabs(ang - P.turn) > o.turn_tolerance * P.turn) {
				res.not_used.push_back(
				    label + ": turned " + fmt(ang / MPCAL_DEG2RAD, 1) +
				    " deg, not the --turn-angle " + fmt(o.turn_angle_deg, 1));
				return;
			}
			const double c = std::fabs(phi.dot(u)) / ang;
			if (c < std::cos(20.0 * MPCAL_DEG2RAD)) {
				res.not_used.push_back(
				    label + ": not about the vertical (" +
				    fmt(std::acos(std::min(1.0, c)) / MPCAL_DEG2RAD, 1) +
				    " deg from it)");
				return;
			}
			mr.sign = phi.dot(u) >= 0 ? 1.0 : -1.0;
		}
		// the rotation about each axis that the gravity directions can see
		const Vector3d up = P.rests[mr.a].u;
		for (int k = 0; k < 3; ++k)
			turned[k] += std::fabs(phi[k]) *
			             (o.method == GyroMethod::Turns
			                  ? 1.0
			                  : std::sqrt(std::max(0.0, 1.0 - up[k] * up[k])));
		mr.label = label;
		P.motions.push_back(mr);
	};
	// Every usable motion links its two rests' headings.
	for (size_t d = 0; d < dets.size(); ++d)
		for (const Motion &m : dets[d].motions) {
			const long a = rest_of[d][m.from], b = rest_of[d][m.to];
			if (m.unusable.empty() && a >= 0 && b >= 0 && m.samples.size() >= 2)
				P.links.push_back(
				    {&m, static_cast<size_t>(a), static_cast<size_t>(b)});
		}
	if (o.method == GyroMethod::Turns && !o.turn_intervals.empty()) {
		std::vector<TurnInterval> given = o.turn_intervals;
		std::vector<const Motion *> with_turn;
		for (size_t k = 0; k < given.size(); ++k) {
			const TurnInterval &ti = given[k];
			const std::string where =
			    (dets.size() > 1 ? "input " + std::to_string(ti.input + 1) + " " : "") +
			    fmt(ti.t0, 2) + "-" + fmt(ti.t1, 2) + " s";
			const std::string label =
			    "turn " + std::to_string(k + 1) + " (" + where + ")";
			const std::string given_s = "--turns: the turn " + where;
			if (ti.input >= dets.size())
				throw UsageError(
				    given_s + ": " +
				    (dets.size() == 1
				         ? std::string("there is one input")
				         : "there are " + std::to_string(dets.size()) + " inputs"));
			const Detection &D = dets[ti.input];
			if (!(ti.t1 > ti.t0))
				throw UsageError(given_s + " ends before it starts");
			if (!(ti.t0 >= D.t_first && ti.t1 <= D.t_last))
				throw UsageError(given_s + " is outside the session (" +
				                 fmt(D.t_first, 2) + "-" + fmt(D.t_last, 2) +
				                 " s)");
			for (size_t j = 0; j < k; ++j)
				if (given[j].input == ti.input && given[j].t0 < ti.t1 &&
				    ti.t0 < given[j].t1)
					throw UsageError(given_s + " overlaps the turn " +
					                 fmt(given[j].t0, 2) + "-" +
					                 fmt(given[j].t1, 2) + " s");
			for (const Interval &iv : D.intervals)
				if (iv.kept && iv.kind == IntervalKind::Static && iv.t0 < ti.t1 &&
				    ti.t0 < iv.t1)
					throw UsageError(given_s + " overlaps the pose at " +
					                 fmt(iv.t0, 2) + "-" + fmt(iv.t1, 2) +
					                 " s");
			const Motion *m = nullptr;
			for (const Motion &c : D.motions)
				if (D.intervals[c.from].t1 <= ti.t0 &&
				    ti.t1 <= D.intervals[c.to].t0)
					m = &c;
			if (!m)
				throw UsageError(given_s +
				                 " does not lie between two rests (a turn "
				                 "starts after one pose and ends before the next)");
			with_turn.push_back(m);
			const long a = rest_of[ti.input][m->from], b = rest_of[ti.input][m->to];
			if (!m->unusable.empty()) {
				res.not_used.push_back(label + ": " + m->unusable);
				continue;
			}
			if (a < 0 || b < 0) {
				res.not_used.push_back(label + ": a rest without gyro data");
				continue;
			}
			size_t i0 = 0, i1 = 0;
			while (i0 < m->samples.size() && m->samples[i0].t < ti.t0)
				++i0;
			i1 = i0;
			while (i1 < m->samples.size() && m->samples[i1].t <= ti.t1)
				++i1;
			if (i1 < i0 + 2) {
				res.not_used.push_back(label + ": fewer than two samples");
				continue;
			}
			take(label, *m, static_cast<size_t>(a), static_cast<size_t>(b), i0, i1);
		}
		// the motions between rests that no given turn lies in: listed, not silently
		// passed over
		size_t mnum = 0;
		for (size_t d = 0; d < dets.size(); ++d)
			for (const Motion &m : dets[d].motions) {
				++mnum;
				if (std::find(with_turn.begin(), with_turn.end(), &m) !=
				    with_turn.end())
					continue;
				res.not_used.push_back("motion " + std::to_string(mnum) + " (" +
				                       fmt(dets[d].intervals[m.from].t1, 1) + "-" +
				                       fmt(dets[d].intervals[m.to].t0, 1) +
				                       " s): no turn of --turns in it");
			}
	} else {
		size_t mnum = 0;
		for (size_t d = 0; d < dets.size(); ++d)
			for (const Motion &m : dets[d].motions) {
				++mnum;
				const long a = rest_of[d][m.from], b = rest_of[d][m.to];
				const Interval &A = dets[d].intervals[m.from],
				               &B = dets[d].intervals[m.to];
				const std::string label =
				    (o.method == GyroMethod::Turns ? "turn " : "motion ") +
				    std::to_string(mnum) + " (" + fmt(A.t1, 1) + "-" +
				    fmt(B.t0, 1) + " s)";
				if (!m.unusable.empty()) {
					res.not_used.push_back(label + ": " + m.unusable);
					continue;
				}
				if (a < 0 || b < 0) {
					res.not_used.push_back(label +
					                       ": a rest without gyro data");
					continue;
				}
				take(label, m, static_cast<size_t>(a), static_cast<size_t>(b), 0,
				     m.samples.size());
			}
	}
	const std::string turned_s = " (rotation seen about x, y, z: " + fmt(turned[0], 1) + ", " +
	                             fmt(turned[1], 1) + ", " + fmt(turned[2], 1) + " rad)";
	const std::string what = o.method == GyroMethod::Turns ? "turns" : "motions between poses";
	if (P.motions.size() < o.min_motions) {
		std::string ax;
		for (int k = 0; k < 3; ++k)
			if (turned[k] < 0.2 * turned.maxCoeff() || turned.maxCoeff() == 0)
				ax += std::string(ax.empty() ? "" : " and ") + "xyz"[k];
		throw FitError(std::to_string(P.motions.size()) + " usable " + what + turned_s +
		               ": the gyro fit needs at least " + std::to_string(o.min_motions) +
		               "; add " + what +
		               (ax.empty() ? std::string() : " with rotations about " + ax) +
		               (o.method == GyroMethod::Turns
		                    ? " (--turn-angle " + fmt(o.turn_angle_deg, 1) + " deg)"
		                    : ""));
	}

	// G where the rests' gravity directions span all three axes
	Matrix3d spread = Matrix3d::Zero();
	Vector3d mu = Vector3d::Zero();
	for (const Rest &R : P.rests)
		mu += R.u / static_cast<double>(P.rests.size());
	for (const Rest &R : P.rests)
		spread += (R.u - mu) * (R.u - mu).transpose() / static_cast<double>(P.rests.size());
	const double min_spread = Eigen::SelfAdjointEigenSolver<Matrix3d>(spread).eigenvalues()[0];
	const bool g_determined = min_spread > 0.02 && P.rests.size() >= 4;
	P.g = o.g_sensitivity == GSensitivity::On ||
	      (o.g_sensitivity == GSensitivity::Auto && g_determined);
	res.g_note = P.g ? (g_determined ? "fitted: the rests' gravity directions span three axes"
	                                 : "fitted (--gyro-g-sensitivity on)")
	                 : (o.g_sensitivity == GSensitivity::Off
	                        ? "not fitted (--gyro-g-sensitivity off)"
	                        : "not fitted: the rests' gravity directions do not span three "
	                          "axes (smallest spread " +
	                              fmt(min_spread, 3) + " of 0.02)");
	P.n = P.g ? kMotionParamsG : kMotionParams;
	res.g_fitted = P.g;
	res.n = P.n;
	P.calibrate_motion_accel(dets);

	// The rests the motions link keep one heading, the rest of them their own: the
	// horizontal Earth rate (0.0032 deg/s at 39 deg N, as large as the noise of a rest's
	// mean and fixed in the Earth) is one unknown vector per chain, carried to every
	// rest of it by the integrated attitude.
	std::vector<int> chain_of(P.rests.size(), -1);
	int chains = 0;
	for (const Link &l : P.links) {
		if (chain_of[l.a] < 0)
			chain_of[l.a] = chains++;
		chain_of[l.b] = chain_of[l.a];
	}
	for (int &c : chain_of)
		if (c < 0)
			c = chains++;
	P.chain_basis.assign(static_cast<size_t>(chains), Eigen::Matrix<double, 3, 2>::Zero());
	std::vector<bool> rooted(static_cast<size_t>(chains), false);
	for (size_t k = 0; k < P.rests.size(); ++k) {
		Rest &R = P.rests[k];
		R.chain = chain_of[k];
		if (!rooted[static_cast<size_t>(R.chain)]) {
			rooted[static_cast<size_t>(R.chain)] = true;
			P.chain_basis[static_cast<size_t>(R.chain)] = tangent_basis(R.u);
		}
	}
	P.nh = o.latitude_deg ? 2 * chains : 0;

	setup_scale_tempco(P, o, res);

	// start: K = I, the bias (and G) from the rests alone
	VectorXd p = VectorXd::Zero(P.cols());
	{
		const int nb = P.g ? 12 : 3;
		MatrixXd A = MatrixXd::Zero(3 * static_cast<int>(P.rests.size()), nb);
		VectorXd y(A.rows());
		for (size_t k = 0; k < P.rests.size(); ++k) {
			const int r0 = 3 * static_cast<int>(k);
			A.block<3, 3>(r0, 0).setIdentity();
			if (P.g)
				for (int j = 0; j < 9; ++j)
					A(r0 + j / 3, 3 + j) = P.rests[k].f[j % 3];
			y.segment<3>(r0) = P.rests[k].g - P.earth_up * P.rests[k].u;
		}
		const VectorXd x = A.colPivHouseholderQr().solve(y);
		p.head<3>() = x.head<3>();
		if (P.g)
			p.segment<9>(kMotionParams) = x.tail<9>();
	}
	if (P.nt)
		check_scale_tempco_sigma(P, o, p, res);

	// Levenberg-Marquardt, twice: the chains' attitudes from the starting values, then
	// again from the first solution's
	int it = 0;
	for (int pass = 0; pass < (P.nh ? 2 : 1); ++pass) {
		if (P.nh)
			P.chain_attitudes(p);
		res.converged = false;
		P.evaluate(p, false);
		double cost = 0.5 * P.r.squaredNorm(), lambda = 1e-3;
		if (pass == 0)
			res.history.push_back({0, p.head(P.n), cost, 0});
		for (int pass_it = 1; pass_it <= o.max_iterations; ++pass_it) {
			++it;
			const MatrixXd A = P.J.transpose() * P.J;
			const VectorXd gr = P.J.transpose() * P.r;
			bool accepted = false;
			VectorXd step;
			for (int tries = 0; tries < 12 && !accepted; ++tries) {
				MatrixXd Ad = A;
				// a floor on the damping keeps an undetermined direction (zero
				// column) from making the system singular: the observability check
				// names it
				Ad.diagonal() +=
				    lambda * A.diagonal().cwiseMax(1e-12 * A.diagonal().maxCoeff());
				step = Ad.ldlt().solve(-gr);
				const VectorXd pn = p + step;
				const VectorXd r_old = P.r;
				const MatrixXd J_old = P.J;
				P.evaluate(pn, false);
				const double c = 0.5 * P.r.squaredNorm();
				if (std::isfinite(c) && c <= cost) {
					accepted = true;
					const double drop = cost - c;
					p = pn;
					cost = c;
					lambda = std::max(lambda / 10.0, 1e-12);
					res.history.push_back({it, p.head(P.n), cost, lambda});
					res.iterations = it;
					if (drop <= 1e-12 * std::max(1.0, cost))
						res.converged = true;
				} else {
					P.r = r_old;
					P.J = J_old;
					lambda *= 10.0;
				}
			}
			if (!accepted) {
				res.converged =
				    true; // no step lowers the cost: at the minimum to rounding
				break;
			}
			// a step far below every parameter's uncertainty: converged
			const VectorXd sd =
			    A.diagonal().cwiseMax(1e-300).cwiseInverse().cwiseSqrt();
			if (res.converged || (step.cwiseAbs().array() <= 1e-8 * sd.array()).all()) {
				res.converged = true;
				break;
			}
		}
	}
	P.evaluate(p, true);
	const MatrixXd A = P.J.transpose() * P.J;

	// observability: the parameters in the badly determined directions
	{
		VectorXd scale(P.n); // to rad (bias times one second) for the sigma limit
		scale.setConstant(1.0);
		scale.head<3>().setConstant(P.ur);
		if (P.g)
			scale.tail<9>().setConstant(P.ur * (accel.target > 0 ? accel.target : 1.0));
		const int cols = P.cols();
		const VectorXd dA = A.diagonal().cwiseMax(1e-300).cwiseSqrt();
		const MatrixXd An =
		    dA.cwiseInverse().asDiagonal() * A * dA.cwiseInverse().asDiagonal();
		Eigen::SelfAdjointEigenSolver<MatrixXd> es(An);
		std::vector<int> bad;
		const double emax = es.eigenvalues().maxCoeff();
		for (int k = 0; k < cols; ++k)
			if (es.eigenvalues()[k] < 1e-10 * emax)
				for (int j = 0; j < P.n; ++j)
					if (std::fabs(es.eigenvectors()(j, k)) > 0.3)
						bad.push_back(j);
		if (bad.empty()) {
			const MatrixXd Ai = A.ldlt().solve(MatrixXd::Identity(cols, cols));
			for (int j = 0; j < P.n; ++j)
				if (!(std::sqrt(std::max(0.0, Ai(j, j))) * scale[j] <= o.max_sigma))
					bad.push_back(j);
		}
		if (!bad.empty()) {
			std::sort(bad.begin(), bad.end());
			bad.erase(std::unique(bad.begin(), bad.end()), bad.end());
			std::string names;
			for (int j : bad)
				names +=
				    std::string(names.empty() ? "" : ", ") + kMotionParamNames[j];
			throw FitError("the " + std::to_string(P.motions.size()) + " " + what +
			               turned_s + " do not determine " + names + ": " +
			               missing_what(bad, o.method, turned));
		}
	}

	// the gyro's parameters with the Earth rate's marginalised out
	res.p = p.head(P.n);
	const MatrixXd cov_all = A.ldlt().solve(MatrixXd::Identity(P.cols(), P.cols()));
	res.cov_white = cov_all.topLeftCorner(P.n, P.n);
	// the accelerometer calibration's error moves the gravity directions
	const MatrixXd Sa = -(cov_all * P.J.transpose() * P.Ja).topRows(P.n);
	res.cov = res.cov_white + Sa * P.cov_a * Sa.transpose();
	res.sigma = res.cov.diagonal().cwiseMax(0).cwiseSqrt();
	res.sigma_white = res.cov_white.diagonal().cwiseMax(0).cwiseSqrt();
	for (int k = 1; 3 * k <= P.nt; ++k)
		for (int a = 0; a < 3; ++a) {
			const int c = P.tempco_col(k, a);
			const VectorXd s = -(cov_all.row(c) * P.J.transpose() * P.Ja).transpose();
			res.ks(a, k - 1) = p[c];
			res.ks_sigma_white(a, k - 1) = std::sqrt(std::max(0.0, cov_all(c, c)));
			res.ks_sigma(a, k - 1) =
			    std::sqrt(std::max(0.0, cov_all(c, c) + s.dot(P.cov_a * s)));
		}
	res.chi2 = P.r.squaredNorm();
	res.dof = P.rows() - P.cols();
	double ss = 0;
	int nr = 0;
	for (const auto &[row, len] : P.blocks) {
		res.residual_sigmas.push_back(std::sqrt(P.r.segment(row, len).squaredNorm() / len));
		nr += len;
	}
	// unwhitened motion residual, rad
	{
		Matrix3d C, Mh;
		Vector3d Phi;
		MatrixXd S, Sphi;
		for (const MotionRef &mr : P.motions) {
			P.integrate(mr, P.at_temperature(p, mr.dT), C, Phi, S, Sphi, Mh);
			const Rest &Ra = P.rests[mr.a], &Rb = P.rests[mr.b];
			const Vector3d earth =
			    P.ur * (P.earth_up * mr.T * Ra.u + Mh * P.earth_horizontal(Ra, p));
			ss += o.method == GyroMethod::Turns
			          ? (Phi - P.turn * mr.sign * Ra.u - earth).squaredNorm()
			          : (C.transpose() * Ra.u - Rb.u).squaredNorm();
		}
	}
	res.rms_rad = nr ? std::sqrt(ss / nr) : 0;
	for (const MotionRef &mr : P.motions)
		res.used.push_back(mr.label);

	// jackknife over the motions: two Gauss-Newton steps without each from the full
	// solution, linearised at it
	res.sigma_jackknife = VectorXd::Constant(P.n, NAN);
	if (o.jackknife && P.motions.size() >= 3) {
		const VectorXd gr = P.J.transpose() * P.r;
		std::vector<VectorXd> est;
		VectorXd mean = VectorXd::Zero(P.cols());
		for (const auto &[row, len] : P.blocks) {
			const MatrixXd Jm = P.J.middleRows(row, len);
			const VectorXd rm = P.r.segment(row, len);
			const MatrixXd Am = A - Jm.transpose() * Jm;
			const VectorXd d = Am.ldlt().solve(-(gr - Jm.transpose() * rm));
			est.push_back(p + d);
			mean += est.back() / static_cast<double>(P.blocks.size());
		}
		VectorXd var = VectorXd::Zero(P.cols());
		for (const VectorXd &e : est)
			var += (e - mean).cwiseAbs2();
		const double N = static_cast<double>(est.size());
		const VectorXd sj = (var * (N - 1) / N).cwiseSqrt();
		res.sigma_jackknife = sj.head(P.n);
		for (int k = 1; 3 * k <= P.nt; ++k)
			for (int a = 0; a < 3; ++a)
				res.ks_sigma_jackknife(a, k - 1) = sj[P.tempco_col(k, a)];
	}
	return res;
}

} // namespace mpcal
