// The calibration report page; see html_report.hpp. The numbers are prepared here
// (projections, decimation, model curves) and handed to the page as one JSON block;
// the page's own script only hands them to Chart.js and checks what was drawn.
#include "core/html_report.hpp"

#include "core/errors.hpp"
#include "core/model.hpp"
#include "core/user_file.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <sstream>

#ifndef MPCAL_CHARTJS_PATH
#define MPCAL_CHARTJS_PATH "/usr/share/javascript/chart.js/chart.min.js"
#endif

namespace mpcal
{

using nlohmann::ordered_json;

std::string chartjs_path()
{
	const char *env = std::getenv("MPCAL_CHARTJS");
	return env && *env ? std::string(env) : std::string(MPCAL_CHARTJS_PATH);
}

std::string read_chartjs()
{
	const std::string path = chartjs_path();
	std::ifstream f(path, std::ios::binary);
	std::ostringstream s;
	if (f)
		s << f.rdbuf();
	if (!f || s.str().empty())
		throw Error(
		    kExitNoInput,
		    path + ": cannot read Chart.js, which the report inlines (install the Debian "
		           "package libjs-chart.js, or set MPCAL_CHARTJS to its chart.min.js)");
	return s.str();
}

Eigen::Vector2d equal_area(const Eigen::Vector3d &u)
{
	const Eigen::Vector3d n = u.normalized();
	// about +z for the upper hemisphere, about -z (seen from below: x kept, y
	// mirrored so that the two disks join along the equator) for the lower
	const double z = std::fabs(n.z());
	const double k = std::sqrt(2.0 / (1.0 + z));
	return {k * n.x(), (n.z() >= 0 ? 1.0 : -1.0) * k * n.y()};
}

namespace
{

std::string html_escape(const std::string &s)
{
	std::string o;
	o.reserve(s.size());
	for (const char c : s) {
		switch (c) {
		case '&':
			o += "&amp;";
			break;
		case '<':
			o += "&lt;";
			break;
		case '>':
			o += "&gt;";
			break;
		case '"':
			o += "&quot;";
			break;
		default:
			o += c;
		}
	}
	return o;
}

std::string num(double x, int digits = 6)
{
	if (!std::isfinite(x))
		return "&ndash;";
	char b[48];
	std::snprintf(b, sizeof b, "%.*g", digits, x);
	return b;
}

// One datum of a chart: a point (x, y, and a label for its tooltip), a value on a
// category axis, a floating bar [lo, hi], or nothing (null). NaN is written as null
// (the page skips it).
struct Item {
	enum Kind { Point, Value, Bar, Null } kind = Null;
	double x = NAN, y = NAN;
	std::string label;
};

Item jnum(double x)
{
	return std::isfinite(x) ? Item{Item::Value, x, NAN, {}} : Item{};
}

Item bar(double lo, double hi)
{
	return Item{Item::Bar, lo, hi, {}};
}

void put_number(std::string &o, double x)
{
	if (!std::isfinite(x)) {
		o += "null";
		return;
	}
	char b[32];
	const auto r = std::to_chars(b, b + sizeof b, x, std::chars_format::general, 7);
	o.append(b, r.ptr);
}

// A dataset's data as JSON, written directly: thousands of points per report, which
// a JSON object per point would make the slowest part of the report (the page turns
// the arrays back into points).
class Points
{
      public:
	static Points array()
	{
		return {};
	}
	void push_back(Item it)
	{
		items_.push_back(std::move(it));
	}
	bool empty() const
	{
		return items_.empty();
	}
	void write(std::string &o) const
	{
		o += '[';
		for (size_t i = 0; i < items_.size(); ++i) {
			const Item &it = items_[i];
			if (i)
				o += ',';
			switch (it.kind) {
			case Item::Null:
				o += "null";
				break;
			case Item::Value:
				put_number(o, it.x);
				break;
			case Item::Bar:
			case Item::Point:
				o += '[';
				put_number(o, it.x);
				o += ',';
				put_number(o, it.y);
				if (!it.label.empty())
					o += "," + ordered_json(it.label).dump();
				o += ']';
				break;
			}
		}
		o += ']';
	}

      private:
	std::vector<Item> items_;
};

// Every k-th index so that at most max_points remain (the last one kept).
std::vector<size_t> decimate(size_t n, size_t max_points)
{
	std::vector<size_t> idx;
	if (n == 0)
		return idx;
	const size_t step = std::max<size_t>(1, (n + max_points - 1) / max_points);
	for (size_t i = 0; i < n; i += step)
		idx.push_back(i);
	if (idx.back() != n - 1)
		idx.push_back(n - 1);
	return idx;
}

constexpr size_t kMaxPoints = 1500;

Item xy(double x, double y, std::string label = {})
{
	return Item{Item::Point, x, y, std::move(label)};
}

struct Dataset {
	std::string label, color;
	bool line = false, dashed = false;
	Points data;
};

// A chart the page draws: its id, Chart.js type, axis titles and scales, datasets.
struct Chart {
	std::string id, type = "scatter", x_title, y_title;
	bool x_log = false, y_log = false, square = false, x_category = false;
	ordered_json labels = ordered_json::array(); // category axis
	std::vector<Dataset> datasets;
	void write(std::string &o) const
	{
		std::string meta =
		    ordered_json{{"id", id},         {"type", type},    {"x", x_title},
		                 {"y", y_title},     {"xlog", x_log},   {"ylog", y_log},
		                 {"square", square}, {"labels", labels}}
		        .dump();
		meta.pop_back(); // the closing brace: the datasets follow
		o += meta + ",\"datasets\":[";
		for (size_t i = 0; i < datasets.size(); ++i) {
			const Dataset &d = datasets[i];
			if (i)
				o += ',';
			std::string head = ordered_json{
			    {"label", d.label},
			    {"color", d.color},
			    {"line", d.line},
			    {"dashed",
			     d.dashed}}.dump();
			head.pop_back();
			o += head + ",\"data\":";
			d.data.write(o);
			o += '}';
		}
		o += "]}";
	}
};

Dataset dataset(const std::string &label, Points data, const std::string &color, bool line,
                bool dashed = false)
{
	return Dataset{label, color, line, dashed, std::move(data)};
}

const char *kAxisColor[3] = {"#1f77b4", "#d62728", "#2ca02c"};
const char *kAxisName[3] = {"x", "y", "z"};

class Page
{
      public:
	std::ostringstream body;
	std::vector<Chart> charts;
	void canvas(const Chart &c, const std::string &caption, bool wide = false)
	{
		body << "<figure class=\"" << (wide ? "wide" : "plot") << "\"><canvas id=\"" << c.id
		     << "\" width=\"" << (wide ? 1100 : (c.square ? 640 : 540)) << "\" height=\""
		     << (c.square ? 330 : 300) << "\"></canvas><figcaption>" << caption
		     << "</figcaption></figure>\n";
		charts.push_back(c);
	}
	void absent(const std::string &why)
	{
		body << "<p class=\"absent\">" << html_escape(why) << "</p>\n";
	}
};

// A circle of radius sqrt(2) (a hemisphere's rim) about (cx, 0).
Points rim(double cx)
{
	Points d = Points::array();
	for (int i = 0; i <= 72; ++i) {
		const double a = 2.0 * M_PI * i / 72.0;
		d.push_back(xy(cx + std::sqrt(2.0) * std::cos(a), std::sqrt(2.0) * std::sin(a)));
	}
	return d;
}

constexpr double kDiskOffset = 1.55; // disk centres at -/+ this: upper left, lower right

Item sphere_point(const Eigen::Vector3d &u, const std::string &label)
{
	const Eigen::Vector2d p = equal_area(u);
	const double cx = u.z() >= 0 ? -kDiskOffset : kDiskOffset;
	return xy(cx + p.x(), p.y(), label);
}

void table1(Page &pg, const ReportSensor &s)
{
	const FitResult &r = *s.fit;
	pg.body << "<table><caption>" << html_escape(s.title)
	        << "</caption><tr><th>parameter</th><th>unit</th><th>value</th><th>variance</th>"
	           "<th>sigma</th><th>sigma (jackknife)</th><th>sigma (white)</th></tr>\n";
	for (int k = 0; k < 9; ++k) {
		const bool held = r.sigma[k] == 0 && r.cov(k, k) == 0;
		const std::string unit = k < 3 ? s.unit : (k < 6 ? "1" : "rad");
		pg.body << "<tr><td>" << kParamNames[static_cast<size_t>(k)] << "</td><td>"
		        << html_escape(unit) << "</td><td>" << num(r.p[k], 7) << "</td><td>"
		        << (held ? "held" : num(r.cov(k, k), 4)) << "</td><td>"
		        << (held ? "held" : num(r.sigma[k], 4)) << "</td><td>"
		        << (held ? "held" : num(r.sigma_jackknife[k], 4)) << "</td><td>"
		        << (held ? "held" : num(r.sigma_white[k], 4)) << "</td></tr>\n";
	}
	pg.body << "</table>\n<table class=\"stats\"><tr><th>observations</th><td>" << s.obs->size()
	        << "</td><th>iterations</th><td>" << r.iterations
	        << (r.converged ? " (converged)" : " (NOT converged)")
	        << "</td><th>residual RMS</th><td>" << num(r.rms_residual, 4) << " "
	        << html_escape(s.unit) << "</td><th>chi2/dof</th><td>"
	        << num(r.dof > 0 ? r.chi2 / r.dof : NAN, 4) << " (dof " << r.dof
	        << ")</td><th>condition</th><td>" << num(r.obs.condition, 3)
	        << "</td><th>outliers</th><td>" << r.outliers.size() << "</td></tr></table>\n";
}

void sphere_section(Page &pg, const ReportSensor &s, size_t k)
{
	const FitResult &r = *s.fit;
	const auto &obs = *s.obs;
	Chart c;
	c.id = "sphere" + std::to_string(k);
	c.square = true;
	c.x_title = "upper hemisphere (z up) | lower hemisphere (z down), equal-area";
	c.y_title = "";
	Points kept = Points::array(), out = Points::array();
	for (size_t i = 0; i < obs.size(); ++i) {
		const bool outlier =
		    std::find(r.outliers.begin(), r.outliers.end(), i) != r.outliers.end();
		(outlier ? out : kept).push_back(sphere_point(obs[i].mean, obs[i].label));
	}
	c.datasets.push_back(dataset("rim", rim(-kDiskOffset), "#999999", true));
	c.datasets.push_back(dataset("rim ", rim(kDiskOffset), "#999999", true));
	c.datasets.push_back(dataset(s.gyro ? "plate segments (rotation axis)" : "poses (up)", kept,
	                             "#1f77b4", false));
	if (!out.empty())
		c.datasets.push_back(dataset("outliers", out, "#d62728", false));
	if (r.next) {
		Points nx = Points::array();
		nx.push_back(sphere_point(r.next->gravity_dir,
		                          std::string("next: reduces sigma(") +
		                              kParamNames[static_cast<size_t>(r.next->parameter)] +
		                              ") from " + num(r.next->sigma_before, 3) + " to " +
		                              num(r.next->sigma_after, 3)));
		c.datasets.push_back(dataset("suggested next orientation", nx, "#2ca02c", false));
	}
	// the axes' ends, as a compass
	Points ends = Points::array();
	for (int a = 0; a < 3; ++a)
		for (const double sg : {1.0, -1.0}) {
			Eigen::Vector3d u = Eigen::Vector3d::Zero();
			u[a] = sg;
			if (a < 2)
				u.z() = 1e-9; // the rim of the upper disk
			ends.push_back(
			    sphere_point(u, std::string(sg > 0 ? "+" : "-") + kAxisName[a]));
		}
	c.datasets.push_back(dataset("axis ends", ends, "#000000", false));
	std::string cap = s.gyro ? "Rotation axes of the plate segments (the gyro's measured rate "
	                           "direction), each hemisphere in Lambert's equal-area "
	                           "projection."
	                         : "Gravity directions of the poses (the specific force, up, in "
	                           "sensor axes), each hemisphere in Lambert's equal-area "
	                           "projection: equal areas of the sphere stay equal.";
	if (r.next)
		cap += " Green: the orientation to add next.";
	else
		cap += " No next orientation was suggested.";
	pg.canvas(c, html_escape(cap));
	if (s.gyro) {
		pg.body
		    << "<table><caption>Plate segments</caption><tr><th>segment</th><th>|rate| ("
		    << html_escape(s.unit) << ")</th><th>known rate</th><th>from (s)</th><th>to "
		    << "(s)</th></tr>\n";
		for (const auto &o : obs)
			pg.body << "<tr><td>" << html_escape(o.label) << "</td><td>"
			        << num(o.mean.norm(), 6) << "</td><td>" << num(o.target, 6)
			        << "</td><td>" << num(o.t0, 5) << "</td><td>" << num(o.t1, 5)
			        << "</td></tr>\n";
		pg.body << "</table>\n";
	}
}

void residual_section(Page &pg, const ReportSensor &s, size_t k)
{
	const FitResult &r = *s.fit;
	Chart c;
	c.id = "residuals" + std::to_string(k);
	c.type = "bar";
	c.x_category = true;
	c.x_title = s.gyro ? "plate segment" : "pose";
	c.y_title = "residual |f| - target (" + s.unit + ")";
	Points bars = Points::array(), pts = Points::array(), outl = Points::array();
	for (size_t i = 0; i < r.residual.size(); ++i) {
		c.labels.push_back(std::to_string(i + 1));
		const double sg = i < r.residual_sigma.size() ? r.residual_sigma[i] : NAN;
		bars.push_back(bar(r.residual[i] - sg, r.residual[i] + sg));
		const bool outlier =
		    std::find(r.outliers.begin(), r.outliers.end(), i) != r.outliers.end();
		pts.push_back(outlier ? Item{} : jnum(r.residual[i]));
		outl.push_back(outlier ? jnum(r.residual[i]) : Item{});
	}
	c.datasets.push_back(dataset("residual +- 1 sigma", bars, "#aec7e8", false));
	c.datasets.push_back(dataset("residual", pts, "#1f77b4", false));
	if (!r.outliers.empty())
		c.datasets.push_back(dataset("outlier", outl, "#d62728", false));
	pg.canvas(c,
	          html_escape("Residual of every " +
	                      std::string(s.gyro ? "plate segment" : "pose") +
	                      " with its 1-sigma bar (its noise at the fitted parameters); "
	                      "outliers (|studentised residual| above the limit) in red: " +
	                      std::to_string(r.outliers.size()) + "."),
	          true);
}

void history_section(Page &pg, const ReportSensor &s, size_t k)
{
	const FitResult &r = *s.fit;
	if (r.history.empty()) {
		pg.absent("No iteration history was kept for the " + s.name + " fit.");
		return;
	}
	for (int j = 0; j < 9; ++j) {
		Chart c;
		c.id = "history" + std::to_string(k) + "_" + std::to_string(j);
		c.type = "line";
		c.x_title = "iteration";
		const std::string unit = j < 3 ? s.unit : (j < 6 ? "" : "rad");
		c.y_title = std::string(kParamNames[static_cast<size_t>(j)]) +
		            (unit.empty() ? "" : " (" + unit + ")");
		Points d = Points::array();
		for (const auto &h : r.history)
			d.push_back(xy(h.iteration, h.p[j]));
		c.datasets.push_back(
		    dataset(kParamNames[static_cast<size_t>(j)], d, "#1f77b4", true));
		pg.body << "<figure class=\"small\"><canvas id=\"" << c.id
		        << "\" width=\"360\" height=\"220\"></canvas></figure>\n";
		pg.charts.push_back(c);
	}
}

double model_adev(const AxisNoise &n, double tau)
{
	double v = 0;
	if (n.has_white())
		v += n.white * n.white / tau;
	if (n.has_bias())
		v += n.bias_sigma * n.bias_sigma * gauss_markov_avar(tau / n.bias_tau_s);
	if (n.has_random_walk())
		v += n.random_walk * n.random_walk * tau / 3.0;
	return v > 0 ? std::sqrt(v) : NAN;
}

void allan_section(Page &pg, const ReportInput &in)
{
	pg.body << "<h2 id=\"sec-allan\">Allan deviation and noise terms</h2>\n";
	if (!in.rest_noise) {
		pg.absent("No Allan deviation: " + in.rest_noise_what);
		return;
	}
	const NoiseMeasurement &m = *in.rest_noise;
	pg.body << "<p>" << html_escape(in.rest_noise_what) << ": " << m.samples << " samples at "
	        << num(m.rate_hz, 5) << " Hz. Points with their 68 % "
	        << "interval; dashed: the fitted model N&sup2;/&tau; + Gauss-Markov bias + "
	           "K&sup2;&tau;/3.</p>\n";
	pg.body << "<table><tr><th>axis</th><th>white N</th><th>bias sigma</th><th>bias tau "
	           "(s)</th><th>random walk K</th><th>not resolved</th></tr>\n";
	for (int tri = 0; tri < (m.has_gyro ? 2 : 1); ++tri) {
		const AxisNoiseFit *f = tri == 0 ? m.accel : m.gyro;
		const std::string u = tri == 0 ? unit_name(m.accel_unit) : unit_name(m.gyro_unit);
		Chart c;
		c.id = tri == 0 ? "allan_accel" : "allan_gyro";
		c.x_log = c.y_log = true;
		c.x_title = "cluster time tau (s)";
		c.y_title = "Allan deviation (" + u + ")";
		for (int a = 0; a < 3; ++a) {
			const std::string name = std::string(tri == 0 ? "a" : "g") + kAxisName[a];
			const ChannelAllan *ch = nullptr;
			for (const auto &cc : m.channels)
				if (cc.name == name)
					ch = &cc;
			pg.body << "<tr><td>" << name << "</td><td>" << num(f[a].noise.white, 4)
			        << " " << html_escape(u) << "/&radic;Hz</td><td>"
			        << num(f[a].noise.bias_sigma, 4) << "</td><td>"
			        << num(f[a].noise.bias_tau_s, 4) << "</td><td>"
			        << num(f[a].noise.random_walk, 4) << "</td><td>"
			        << html_escape(f[a].white_reason + " " + f[a].bias_reason + " " +
			                       f[a].random_walk_reason)
			        << "</td></tr>\n";
			if (!ch)
				continue;
			Points pts = Points::array(), lo = Points::array(), hi = Points::array(),
			       mod = Points::array();
			for (const auto &p : ch->points) {
				pts.push_back(xy(p.tau_s, p.adev()));
				lo.push_back(xy(p.tau_s, p.adev_lo));
				hi.push_back(xy(p.tau_s, p.adev_hi));
				mod.push_back(xy(p.tau_s, model_adev(f[a].noise, p.tau_s)));
			}
			c.datasets.push_back(dataset(name, pts, kAxisColor[a], true));
			c.datasets.push_back(dataset(name + " 68 % low", lo, kAxisColor[a], false));
			c.datasets.push_back(
			    dataset(name + " 68 % high", hi, kAxisColor[a], false));
			c.datasets.push_back(
			    dataset(name + " model", mod, kAxisColor[a], true, true));
		}
		if (c.datasets.empty())
			continue;
		pg.canvas(c, tri == 0 ? "Accelerometers" : "Gyroscopes");
	}
	pg.body << "</table>\n";
}

// The fitted model's bias change b(T) - b(T0) (which = 0, in the sensor's unit) or
// scale change s(T) - s(T0) (which = 1, in ppm) of each axis over the fitted range
// and its margin, with the poses' temperatures marked on the curves; without them the
// range is that of the observations named by range_of.
void temperature_model_chart(Page &pg, const std::string &id, const std::string &what,
                             const std::string &unit, double t0, double tmin, double tmax,
                             const std::vector<double> &poses,
                             const std::function<double(int axis, double dT)> &change,
                             const char *range_of = "rests")
{
	Chart c;
	c.id = id;
	c.type = "scatter";
	c.x_title = "temperature (C)";
	c.y_title = what + " change from " + num(t0, 4) + " C (" + unit + ")";
	const double lo = tmin - kTempMarginC, hi = tmax + kTempMarginC;
	for (int a = 0; a < 3; ++a) {
		Points curve = Points::array(), at_poses = Points::array();
		for (int k = 0; k <= 60; ++k) {
			const double T = lo + (hi - lo) * k / 60.0;
			curve.push_back(xy(T, change(a, T - t0)));
		}
		for (const size_t i : decimate(poses.size(), kMaxPoints))
			at_poses.push_back(xy(poses[i], change(a, poses[i] - t0)));
		const std::string name = std::string(kAxisName[a]);
		c.datasets.push_back(dataset(name + " model", curve, kAxisColor[a], true));
		if (!poses.empty())
			c.datasets.push_back(
			    dataset(name + " at the poses", at_poses, kAxisColor[a], false));
	}
	pg.canvas(c, html_escape("The fitted " + what + " change of each axis over the " +
	                         num(tmin, 4) + " to " + num(tmax, 4) + " C of the " +
	                         (poses.empty() ? range_of : "poses") + " and the " +
	                         num(kTempMarginC, 2) +
	                         " C margin in which a calibration still applies" +
	                         (poses.empty() ? "." : "; the markers are the poses.")));
}

void temperature_section(Page &pg, const ReportInput &in)
{
	pg.body << "<h2 id=\"sec-temperature\">Temperature</h2>\n";
	const Detection *det = in.detection;
	std::vector<double> t, temp;
	if (det)
		for (size_t k = 0; k < det->temp_seconds.size(); ++k)
			if (std::isfinite(det->temp_seconds[k])) {
				// the middle of second k, from the first sample
				t.push_back(det->temp_t0 - det->t_first + static_cast<double>(k) +
				            0.5);
				temp.push_back(det->temp_seconds[k]);
			}
	if (t.size() < 2) {
		pg.absent("No temperature in the input: no temperature plot.");
	} else {
		// the warm-up's end as mpcal detect says it, from the same one-second means
		const double at = temperature_settled_at(det->temp_t0, det->temp_seconds);
		const double w = at - det->t_first;
		Chart c;
		c.id = "temperature";
		c.type = "line";
		c.x_title = "time from the start (s)";
		c.y_title = "temperature (C)";
		Points d = Points::array();
		for (const size_t i : decimate(t.size(), kMaxPoints))
			d.push_back(xy(t[i], temp[i]));
		c.datasets.push_back(dataset("temperature", d, "#d62728", true));
		if (std::isfinite(w)) {
			const auto [mn, mx] = std::minmax_element(temp.begin(), temp.end());
			Points m = Points::array();
			m.push_back(xy(w, *mn));
			m.push_back(xy(w, *mx));
			c.datasets.push_back(dataset("end of warm-up", m, "#555555", true, true));
		}
		const std::string settled =
		    std::isfinite(w) ? "the unit settled (below " + num(kTempSettledRateCPerS, 2) +
		                           " C/s over " + num(kTempSettledWindowS, 2) + " s) at " +
		                           num(w, 4) + " s"
		                     : "the temperature did not settle (rate below " +
		                           num(kTempSettledRateCPerS, 2) + " C/s over " +
		                           num(kTempSettledWindowS, 2) + " s)";
		pg.canvas(c,
		          html_escape("Temperature over the session (one-second means, " +
		                      num(t.back() + 0.5, 4) + " s); " + settled + "."),
		          true);
	}
	pg.body << "<p>" << html_escape(in.temperature_model) << "</p>\n";
	if (const TempFitResult *m = in.accel_temperature) {
		temperature_model_chart(
		    pg, "temperature-accel-bias", "accelerometer bias", in.accel_unit,
		    m->reference_c, m->tmin, m->tmax, m->pose_temps, [m](int a, double dT) {
			    double d = 0;
			    for (int k = 1; k <= m->order; ++k)
				    d += m->coefficient(0, k)[a] * std::pow(dT, k);
			    return d;
		    });
		temperature_model_chart(
		    pg, "temperature-accel-scale", "accelerometer scale", "ppm", m->reference_c,
		    m->tmin, m->tmax, m->pose_temps, [m](int a, double dT) {
			    double d = 0;
			    for (int k = 1; k <= m->order; ++k)
				    d += m->coefficient(1, k)[a] * std::pow(dT, k);
			    return d * 1e6;
		    });
	}
	if (const GyroTempResult *g = in.gyro_temperature) {
		temperature_model_chart(pg, "temperature-gyro-bias", "gyro bias", in.gyro_unit,
		                        g->reference_c, g->tmin, g->tmax, {},
		                        [g](int a, double dT) {
			                        double d = 0;
			                        for (int k = 1; k <= g->order; ++k)
				                        d += g->kb(a, k - 1) * std::pow(dT, k);
			                        return d;
		                        });
	}
	if (const MotionCalResult *m = in.gyro_motion; m && in.gyro_temperature) {
		pg.body << "<p>"
		        << html_escape(
		               "Gyro scale temperature coefficients: " + m->scale_tempco_note + ".")
		        << "</p>\n";
		if (m->scale_tempco_order > 0)
			temperature_model_chart(
			    pg, "temperature-gyro-scale", "gyro scale", "ppm", m->reference_c,
			    m->rotation_tmin, m->rotation_tmax, {},
			    [m](int a, double dT) {
				    double d = 0;
				    for (int k = 1; k <= m->scale_tempco_order; ++k)
					    d += m->ks(a, k - 1) * std::pow(dT, k);
				    return d * 1e6;
			    },
			    "rotations");
	}
}

void kf_section(Page &pg, const ReportInput &in)
{
	pg.body << "<h2 id=\"sec-kalman\">Static Kalman filter (the paper's Figures 1-5)</h2>\n";
	if (!in.kf) {
		pg.absent("No Kalman filter plots: " + in.kf_absent);
		return;
	}
	const ReportKf &k = *in.kf;
	pg.body << "<p>" << html_escape(k.what) << "</p>\n";
	const size_t n = k.raw_acc.size();
	auto series_chart =
	    [&](const std::string &id, const std::string &ytitle,
	        const std::vector<std::pair<std::string, const std::vector<Eigen::Vector3d> *>>
	            &cols,
	        const std::vector<int> &axes, size_t count, const std::string &cap) {
		    Chart c;
		    c.id = id;
		    c.type = "line";
		    c.x_title = "sample";
		    c.y_title = ytitle;
		    int colour = 0;
		    for (const auto &[name, col] : cols)
			    for (const int a : axes) {
				    Points d = Points::array();
				    for (const size_t i : decimate(count, kMaxPoints))
					    d.push_back(xy(static_cast<double>(i), (*col)[i](a)));
				    c.datasets.push_back(dataset(
				        name + " " + kAxisName[a], d,
				        axes.size() > 1 ? kAxisColor[a] : kAxisColor[colour++ % 3],
				        true));
			    }
		    pg.canvas(c, html_escape(cap));
	    };
	series_chart("kf_fig1", "x acceleration (m/s2)",
	             {{"without filter", &k.raw_acc}, {"with filter", &k.kf_acc}}, {0}, n,
	             "Figure 1: x acceleration without and with the Kalman filter, " +
	                 std::to_string(n) + " samples.");
	series_chart("kf_fig2", "x acceleration (m/s2)",
	             {{"without filter", &k.raw_acc}, {"with filter", &k.kf_acc}}, {0},
	             std::min<size_t>(n, 500), "Figure 2: the same, the first 500 samples.");
	series_chart("kf_fig3", "velocity (m/s)", {{"with filter", &k.kf_vel}}, {0, 1, 2}, n,
	             "Figure 3: velocity with the Kalman filter (the drift: gravity removed).");
	series_chart("kf_fig4", "position (m)", {{"with filter", &k.kf_pos}}, {0, 1, 2}, n,
	             "Figure 4: position with the Kalman filter.");
	series_chart("kf_fig5", "position (m)", {{"without filter", &k.raw_pos}}, {0, 1, 2}, n,
	             "Figure 5: position without the Kalman filter (the samples integrated "
	             "twice by eq. 13).");
}

void drift_section(Page &pg, const ReportInput &in)
{
	pg.body << "<h2 id=\"sec-drift\">Drift budget (eq. 3)</h2>\n";
	if (!in.drift) {
		pg.absent("No drift budget: no accelerometer calibration.");
		return;
	}
	pg.body
	    << "<p>Position and attitude error of a still unit started at a known place, "
	       "after eq. 3 of Artese &amp; Trecroci (&delta;b<sub>a</sub> &Delta;t&sup2;/2 + "
	       "&delta;b<sub>g</sub> g &Delta;t&sup3;/6 + &delta;&alpha; g &Delta;t&sup2;/2 + "
	       "SF<sub>a</sub> g &Delta;t&sup2;/2; no travel, so the azimuth terms vanish) plus "
	       "the white-noise terms N<sub>a</sub> t<sup>3/2</sup>/&radic;3 and g N<sub>g</sub> "
	       "t<sup>5/2</sup>/&radic;20 in quadrature. Before: "
	    << html_escape(in.drift_before.origin)
	    << ". After: " << html_escape(in.drift_after.origin) << ".</p>\n";
	pg.body << "<table><tr><th>time</th><th>position before (m)</th><th>position after "
	           "(m)</th><th>attitude before (deg)</th><th>attitude after (deg)</th></tr>\n";
	for (const double t : drift_table_times()) {
		const DriftPoint a = drift_at(in.drift_before, t, in.gravity_mps2);
		const DriftPoint b = drift_at(in.drift_after, t, in.gravity_mps2);
		pg.body << "<tr><td>" << num(t) << " s</td><td>" << num(a.pos_total, 4)
		        << "</td><td>" << num(b.pos_total, 4) << "</td><td>"
		        << num(a.att_total * 180 / M_PI, 4) << "</td><td>"
		        << num(b.att_total * 180 / M_PI, 4) << "</td></tr>\n";
	}
	pg.body << "</table>\n";
	Chart pos, att;
	pos.id = "drift_position";
	att.id = "drift_attitude";
	pos.type = att.type = "line";
	pos.x_log = pos.y_log = att.x_log = att.y_log = true;
	pos.x_title = att.x_title = "time (s)";
	pos.y_title = "position error (m)";
	att.y_title = "attitude error (deg)";
	Points pb = Points::array(), pa = Points::array(), ab = Points::array(),
	       aa = Points::array();
	for (const double t : drift_plot_times()) {
		const DriftPoint a = drift_at(in.drift_before, t, in.gravity_mps2);
		const DriftPoint b = drift_at(in.drift_after, t, in.gravity_mps2);
		pb.push_back(xy(t, a.pos_total > 0 ? a.pos_total : NAN));
		pa.push_back(xy(t, b.pos_total > 0 ? b.pos_total : NAN));
		ab.push_back(xy(t, a.att_total > 0 ? a.att_total * 180 / M_PI : NAN));
		aa.push_back(xy(t, b.att_total > 0 ? b.att_total * 180 / M_PI : NAN));
	}
	pos.datasets.push_back(dataset("before calibration", pb, "#d62728", true));
	pos.datasets.push_back(dataset("after calibration", pa, "#2ca02c", true));
	att.datasets.push_back(dataset("before calibration", ab, "#d62728", true));
	att.datasets.push_back(dataset("after calibration", aa, "#2ca02c", true));
	pg.canvas(pos, "Position error growth, 1 s to 10 min.");
	pg.canvas(att, "Attitude error growth, 1 s to 10 min.");
}

// Hands the charts to Chart.js, then writes the status the tests read.
const char *kPageScript = R"JS(
(function () {
  var status = { charts: [], errors: [], console_errors: [], blocked: [] };
  window.addEventListener('error', function (e) { status.errors.push(String(e.message)); });
  document.addEventListener('securitypolicyviolation', function (e) {
    status.blocked.push(e.blockedURI + ' (' + e.violatedDirective + ')');
  });
  var consoleError = console.error;
  console.error = function () {
    status.console_errors.push(Array.prototype.join.call(arguments, ' '));
    consoleError.apply(console, arguments);
  };
  function finish() {
    document.getElementById('mpcal-status').textContent = JSON.stringify(status);
  }
  try {
    var data = JSON.parse(document.getElementById('mpcal-data').textContent);
    data.charts.forEach(function (c) { try {
      var el = document.getElementById(c.id);      var sets = c.datasets.map(function (d) {
        if (c.type !== 'bar') {
          d.data = d.data.map(function (p) {
            return p === null ? null : { x: p[0], y: p[1], label: p[2] };
          });
        }
        var dashed = d.dashed ? [6, 4] : [];
        var isBar = c.type === 'bar' && d.label.indexOf('sigma') >= 0;
        return {
          type: c.type === 'bar' ? (isBar ? 'bar' : 'line') : undefined,
          label: d.label, data: d.data, borderColor: d.color, backgroundColor: d.color,
          showLine: d.line, borderDash: dashed, pointRadius: d.line ? 0 : 3,
          borderWidth: d.line ? 1.5 : 1, spanGaps: false, fill: false
        };
      });
      var scales = {
        x: { type: c.labels.length ? 'category' : (c.xlog ? 'logarithmic' : 'linear'),
             title: { display: !!c.x, text: c.x } },
        y: { type: c.ylog ? 'logarithmic' : 'linear', title: { display: !!c.y, text: c.y } }
      };
      if (c.square) {
        scales.x.min = -3.1; scales.x.max = 3.1; scales.y.min = -1.6; scales.y.max = 1.6;
      }
      var cfg = {
        type: c.type === 'bar' ? 'bar' : (c.type === 'line' ? 'line' : 'scatter'),
        data: { labels: c.labels.length ? c.labels : undefined, datasets: sets },
        options: {
          responsive: false, animation: false, parsing: c.type === 'bar' ? undefined : false,
          scales: scales,
          plugins: {
            legend: { labels: { filter: function (i) { return i.text.indexOf('rim') !== 0 &&
                                                             i.text.indexOf('68 %') < 0; } } },
            tooltip: { callbacks: { label: function (ctx) {
              return ctx.raw && ctx.raw.label ? ctx.raw.label : ctx.dataset.label + ': ' +
                JSON.stringify(ctx.raw);
            } } }
          }
        }
      };
      var chart = new Chart(el.getContext('2d'), cfg);
      var points = 0;
      chart.data.datasets.forEach(function (d) {
        d.data.forEach(function (p) {
          var v = p && typeof p === 'object' && !Array.isArray(p) ? p.y : p;
          if (v !== null && v !== undefined) points++;
        });
      });
      status.charts.push({ id: c.id, width: el.clientWidth, height: el.clientHeight,
                           canvas_width: el.width, canvas_height: el.height, points: points,
                           drawn: !!chart.chartArea && chart.chartArea.width > 0 });
    } catch (e) { status.errors.push(c.id + ': ' + String(e && e.stack || e)); } });
  } catch (e) {
    status.errors.push(String(e && e.stack || e));
  }
  finish();
})();
)JS";

const char *kStyle = R"CSS(
body { font-family: sans-serif; margin: 1.5em; color: #222; max-width: 1200px; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; border-bottom: 1px solid #ccc; margin-top: 2em; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.9em; }
td, th { border: 1px solid #ccc; padding: 2px 6px; text-align: right; }
th { background: #f2f2f2; } caption { text-align: left; font-weight: bold; padding: 4px 0; }
figure { display: inline-block; margin: 0.5em; vertical-align: top; }
figcaption { font-size: 0.85em; max-width: 640px; }
.absent { color: #a05000; font-style: italic; }
.warn li { color: #a00000; }
pre { background: #f7f7f7; padding: 0.6em; overflow-x: auto; font-size: 0.8em; }
#mpcal-status { display: none; }
)CSS";

} // namespace

std::string render_html_report(const ReportInput &in, const std::string &chartjs)
{
	Page pg;
	pg.body << "<h1>mpcal calibration report</h1>\n<p>Inputs: ";
	for (size_t i = 0; i < in.sources.size(); ++i)
		pg.body << (i ? ", " : "") << "<code>" << html_escape(in.sources[i]) << "</code>";
	pg.body << "<br>Made by: <code>" << html_escape(in.command) << "</code></p>\n";
	pg.body
	    << "<p>Sections: <a href=\"#sec-tables\">tables</a>, <a "
	       "href=\"#sec-warnings\">warnings</a>, "
	       "<a href=\"#sec-sphere\">orientations</a>, <a "
	       "href=\"#sec-residuals\">residuals</a>, "
	       "<a href=\"#sec-iterations\">iterations</a>, <a href=\"#sec-allan\">Allan "
	       "deviation</a>, "
	       "<a href=\"#sec-temperature\">temperature</a>, <a href=\"#sec-kalman\">Kalman "
	       "filter</a>, <a href=\"#sec-drift\">drift budget</a>, <a href=\"#sec-text\">text "
	       "report</a>.</p>\n";

	pg.body << "<h2 id=\"sec-tables\">Calibration (Table 1) and fit statistics</h2>\n";
	if (in.sensors.empty())
		pg.absent("No sensor was fitted.");
	for (const auto &s : in.sensors)
		table1(pg, s);

	pg.body << "<h2 id=\"sec-warnings\">Warnings</h2>\n";
	if (in.warnings.empty())
		pg.body << "<p>None.</p>\n";
	else {
		pg.body << "<ul class=\"warn\">\n";
		for (const auto &w : in.warnings)
			pg.body << "<li>" << html_escape(w) << "</li>\n";
		pg.body << "</ul>\n";
	}

	pg.body << "<h2 id=\"sec-sphere\">Orientations</h2>\n";
	if (in.sensors.empty())
		pg.absent("No poses or plate segments were fitted.");
	for (size_t k = 0; k < in.sensors.size(); ++k)
		sphere_section(pg, in.sensors[k], k);

	pg.body << "<h2 id=\"sec-residuals\">Residuals</h2>\n";
	if (in.sensors.empty())
		pg.absent("No fit, no residuals.");
	for (size_t k = 0; k < in.sensors.size(); ++k)
		residual_section(pg, in.sensors[k], k);

	pg.body
	    << "<h2 id=\"sec-iterations\">Parameters per iteration (the paper's Fig. 7/8)</h2>\n";
	if (in.sensors.empty())
		pg.absent("No fit, no iterations.");
	for (size_t k = 0; k < in.sensors.size(); ++k) {
		pg.body << "<h3>" << html_escape(in.sensors[k].name) << "</h3>\n";
		history_section(pg, in.sensors[k], k);
	}

	allan_section(pg, in);
	temperature_section(pg, in);
	kf_section(pg, in);
	drift_section(pg, in);

	pg.body << "<h2 id=\"sec-text\">Text report</h2>\n<pre>" << html_escape(in.text)
	        << "</pre>\n";
	std::string js = "{\"charts\":[";
	for (size_t i = 0; i < pg.charts.size(); ++i) {
		if (i)
			js += ',';
		pg.charts[i].write(js);
	}
	js += "]}";
	// inside <script>: no "</" may close the element
	for (size_t p = 0; (p = js.find("</", p)) != std::string::npos; p += 3)
		js.replace(p, 2, "<\\/");

	std::ostringstream o;
	o << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n"
	     "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; "
	     "script-src 'unsafe-inline'; style-src 'unsafe-inline'; img-src data:\">\n"
	     "<title>mpcal calibration report</title>\n<style>"
	  << kStyle << "</style></head><body>\n"
	  << pg.body.str() << "<pre id=\"mpcal-status\"></pre>\n"
	  << "<script id=\"mpcal-data\" type=\"application/json\">" << js << "</script>\n"
	  << "<script>\n"
	  << chartjs << "\n</script>\n<script>" << kPageScript << "</script>\n</body></html>\n";
	return o.str();
}

void write_html_report(const std::string &path, const ReportInput &in)
{
	write_user_file(path, render_html_report(in, read_chartjs()));
}

} // namespace mpcal
