// The series behind the paper's Figures 1-5: raw and filtered acceleration,
// velocity and position with the filter, and velocity and position without it
// (the raw data integrated with the same eq. 13 recursion). `mpcal kf LOG`
// writes them as CSV.
#ifndef MPCAL_HOST_KF_SERIES_HPP
#define MPCAL_HOST_KF_SERIES_HPP

#include "kf_reference.hpp"

#include <ostream>
#include <vector>

namespace mpcal::kf
{

struct KfSeries {
	double dt = 0.0;
	std::vector<Eigen::Vector3d> raw_acc; // m/s^2, the input
	std::vector<Eigen::Vector3d> kf_acc;  // filtered, m/s^2 (Figures 1, 2)
	std::vector<Eigen::Vector3d> kf_vel;  // m/s (Figure 3)
	std::vector<Eigen::Vector3d> kf_pos;  // m (Figure 4)
	// Without the filter: v_{t} = v_{t-1} + a_{t-1} dt, p_{t} = p_{t-1} + v_{t-1} dt,
	// a_t = raw_acc[t], everything zero before the first sample (Figure 5).
	std::vector<Eigen::Vector3d> raw_vel; // m/s
	std::vector<Eigen::Vector3d> raw_pos; // m
};

// Which implementation runs the series: the full 9-state reference (the
// default, ~26 000 instructions per sample), or its 3x3 block form (~440,
// equal to 1e-9 relative, tested) for recordings of many hours.
enum class KfForm { Full9, Block3 };

// Runs the reference over `accel` (m/s^2, one Vector3d per sample, sample
// interval dt seconds). Throws std::invalid_argument for a bad dt or config.
KfSeries run_kf_series(const std::vector<Eigen::Vector3d> &accel, double dt, const KfConfig &cfg,
                       KfForm form = KfForm::Full9);

// CSV with one header line:
//   sample,t_s,raw_ax,raw_ay,raw_az,kf_ax,kf_ay,kf_az,kf_vx,kf_vy,kf_vz,
//   kf_px,kf_py,kf_pz,raw_vx,raw_vy,raw_vz,raw_px,raw_py,raw_pz
// units m/s^2, m/s, m; t_s = sample * dt; values with 12 significant digits.
void write_kf_series_csv(std::ostream &os, const KfSeries &s);

} // namespace mpcal::kf

#endif
