// Weighted nonlinear least squares for the norm model (eq. 11/12): Levenberg-Marquardt
// with analytic derivatives on pose means, formal covariance, leave-one-pose-out
// jackknife, IRLS robust losses, outlier naming and an observability analysis.
#pragma once

#include "core/model.hpp"

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

namespace mpcal
{

// One pose mean (accelerometer) or one rotation-plate segment mean (gyro).
struct Observation {
	Eigen::Vector3d mean;
	Eigen::Matrix3d cov; // covariance of the mean
	double target = 0;   // |f| this observation must have (g, or the plate rate)
	double t0 = 0, t1 = 0;
	std::string label; // "pose 7 (12.0-17.5 s)"
};

enum class Loss { L2, Huber, Cauchy };

struct FitOptions {
	Loss loss = Loss::L2;
	double loss_scale = 0; // in sigmas; 0: 1.345 (Huber) or 2.385 (Cauchy), 95 % efficient
	int max_iterations = 50;
	bool levenberg = true; // false: plain Gauss-Newton
	bool jackknife = true;
	// Jackknife refits with the full solver instead of the two Gauss-Newton steps
	// from the full solution (for the test that compares the two).
	bool jackknife_full_refits = false;
	double outlier_sigma = 4.0; // |studentised residual| above this names a pose
	double max_sigma = 5e-3;    // worst acceptable sigma, g-equivalent (bias/g, scale, rad)
	double max_condition = 1e10;
	bool fixed[9] = {false, false, false, false, false, false, false, false, false};
	// Optional Gaussian prior on p as whitened rows: residual = prior_rows * p - prior_rhs
	// (the gyro's bias from the static poses).
	Eigen::MatrixXd prior_rows; // m x 9
	Eigen::VectorXd prior_rhs;  // m
	bool has_prior() const
	{
		return prior_rows.rows() > 0;
	}
	double g_scale = 1.0; // divides biases into g-equivalent for observability (target norm)
};

struct IterationRecord {
	int iteration;
	Vec9 p;
	double cost;   // 1/2 sum of squared weighted residuals
	double lambda; // damping used for the step that led here
};

struct Observability {
	int rank = 0;                    // number of well-determined eigen-directions
	int free = 9;                    // number of free parameters
	double condition = 0;            // of the g-equivalent information matrix
	Vec9 sigma_equiv = Vec9::Zero(); // formal sigma in g-equivalent units
	std::vector<int> undetermined;   // parameters in the badly determined directions
	bool ok = false;
};

struct NextPose {
	Eigen::Vector3d gravity_dir;      // unit vector in sensor axes, pointing up (reaction)
	int parameter;                    // the parameter whose sigma it reduces most
	double sigma_before, sigma_after; // in the parameter's own unit
};

struct FitResult {
	Vec9 p = Vec9::Zero();
	Mat9 cov = Mat9::Zero();
	Vec9 sigma = Vec9::Zero();
	Vec9 sigma_jackknife = Vec9::Constant(NAN);
	bool converged = false;
	int iterations = 0;
	double rms_residual = 0; // unweighted, in the observation unit
	double chi2 = 0;         // sum of squared normalised residuals, prior rows included
	int dof = 0;
	Observability obs;
	std::vector<double> residual, residual_sigma, studentized, robust_weight;
	std::vector<size_t> outliers; // indices into the observations
	std::vector<IterationRecord> history;
	std::optional<NextPose> next;
};

// Full fit; throws FitError for too few / degenerate observations (message says what
// to add) and for non-convergence.
FitResult fit_norm_model(const std::vector<Observation> &obs, const FitOptions &opt,
                         const Vec9 &start = Vec9::Zero());

// The core solver alone (no jackknife, no checks): used by the jackknife, the Monte
// Carlo tests and the benchmark.
FitResult solve_norm_model(const std::vector<Observation> &obs, const FitOptions &opt,
                           const Vec9 &start, bool keep_history);

// Information matrix J^T W J (+ prior) at p, in the parameters' own units.
Mat9 information_matrix(const std::vector<Observation> &obs, const FitOptions &opt, const Vec9 &p);

Observability analyse_observability(const Mat9 &info, const FitOptions &opt);

// Searches candidate gravity directions on the sphere for the one orientation that
// most reduces the worst parameter's variance (A-optimal rank-one update).
NextPose suggest_next_pose(const std::vector<Observation> &obs, const FitOptions &opt,
                           const Vec9 &p);

// Number of distinct orientations (measurement directions more than tol_deg apart).
size_t distinct_orientations(const std::vector<Observation> &obs, double tol_deg);

} // namespace mpcal
