#include "core/temperature_fold.hpp"

#include "core/model.hpp"

#include <cmath>
#include <string>

namespace mpcal
{

namespace
{

// f(sample, T) for every sample of every motion with T its temperature (NaN when a
// rest has none).
template <class F> void for_motion_samples(Detection &det, F &&f)
{
	for (Motion &m : det.motions) {
		if (m.samples.empty())
			continue;
		const double t0 = det.intervals[m.from].temp_mean,
		             t1 = det.intervals[m.to].temp_mean;
		const double a = m.samples.front().t, e = m.samples.back().t;
		for (MotionSample &x : m.samples)
			f(x, t0 + (e > a ? (x.t - a) / (e - a) : 0.0) * (t1 - t0));
	}
}

} // namespace

void fold_accel_temperature(std::vector<Detection> &dets, AccelCalResult &acc,
                            const TempFitResult &t, const std::optional<TriadNoise> &wander)
{
	const Vec9 p0 = t.constant();
	const auto fold = [&](const Eigen::Vector3d &l, double T) {
		return std::isfinite(T) ? Eigen::Vector3d(forward(p0, calibrate(t.at(T), l))) : l;
	};
	for (Detection &det : dets) {
		for (Interval &iv : det.intervals)
			iv.acc_mean = fold(iv.acc_mean, iv.temp_mean);
		for_motion_samples(det, [&](MotionSample &x, double T) {
			const Eigen::Vector3d v =
			    fold(Eigen::Vector3d(x.acc[0], x.acc[1], x.acc[2]), T);
			for (int i = 0; i < 3; ++i)
				x.acc[i] = static_cast<float>(v[i]);
		});
	}
	for (Observation &o : acc.obs)
		o.mean = fold(o.mean, o.temp);
	acc.fit.p = p0;
	acc.fit.cov = t.cov.topLeftCorner<9, 9>();
	acc.fit.sigma = t.sigma.head<9>();
	acc.fit.sigma_jackknife = t.sigma_jackknife.head<9>();
	acc.wander = wander ? *wander : TriadNoise{};
}

void compensate_gyro_temperature(std::vector<Detection> &dets, const GyroTempResult &g)
{
	for (Detection &det : dets) {
		for (Interval &iv : det.intervals)
			if (std::isfinite(iv.temp_mean))
				iv.gyr_mean -= g.at(iv.temp_mean) - g.bias;
		for_motion_samples(det, [&](MotionSample &x, double T) {
			if (!std::isfinite(T))
				return;
			const Eigen::Vector3d c = g.at(T) - g.bias;
			for (int i = 0; i < 3; ++i)
				x.gyr[i] = static_cast<float>(x.gyr[i] - c[i]);
		});
	}
}

std::vector<Observation> gyro_rests(const std::vector<Detection> &dets, double g,
                                    std::vector<Eigen::Vector3d> &f)
{
	std::vector<Observation> r;
	for (size_t d = 0; d < dets.size(); ++d)
		for (const Interval &iv : dets[d].intervals) {
			if (!iv.kept || iv.kind != IntervalKind::Static)
				continue;
			Observation o;
			o.mean = iv.gyr_mean;
			o.cov = iv.gyr_cov;
			o.t0 = iv.t0;
			o.t1 = iv.t1;
			o.session = static_cast<int>(d);
			o.temp = iv.temp_mean;
			o.label = "rest at " + std::to_string(iv.t0) + " s";
			r.push_back(o);
			f.push_back(iv.acc_mean / g);
		}
	return r;
}

} // namespace mpcal
