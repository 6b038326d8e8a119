// Human-readable output: the Table 1 style parameter table, fit statistics, the
// detector's interval list, the per-iteration history (Fig. 7/8) as CSV, and a
// session's samples as CSV (mpcal apply).
#pragma once

#include "core/calibrate.hpp"
#include "core/detect.hpp"
#include "core/fit.hpp"

#include <ostream>
#include <string>

namespace mpcal
{

void print_detection(std::ostream &o, const Series &s, const Detection &d, double target);

// What a reader skipped as damaged and the samples that cost, one warning line each
// (nothing for an intact file); lost_summary is the same in a few words for the
// inputs' summary line ("" for an intact file).
void print_damage(std::ostream &o, const Series &s);
std::string lost_summary(const Series &s);

// unit: the bias unit ("g", "deg/s"...); title: e.g. "Accelerometer (eq. 10)".
void print_fit(std::ostream &o, const std::string &title, const FitResult &r,
               const std::vector<Observation> &obs, const std::string &unit, double target_display,
               const std::string &target_what);

void print_six_position(std::ostream &o, const SixPositionResult &r, const std::string &unit);

void write_history_csv(const std::string &path, const FitResult &r);

// t,ax,ay,az[,gx,gy,gz][,temp] with a header line; path "-" is stdout.
void write_series_csv(const std::string &path, const Series &s);

std::string describe_direction(const Eigen::Vector3d &up);

} // namespace mpcal
