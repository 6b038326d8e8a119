// fit_compare: checks an mpcal calibration file against the emulator's ground
// truth: every accelerometer parameter of eq. 10 (bias, scale, the three
// misalignment angles) must lie within K times the uncertainty mpcal reports
// for it. The uncertainty used is the larger of mpcal's sigma and its
// leave-one-pose-out jackknife sigma: mpcal itself says to trust the jackknife
// when the fit's chi2/dof is well above 1, and the larger one never makes the
// check stricter than what the tool claims.
//
// usage: fit_compare TRUTH.json CALIB.json [--k K]   (default K = 3)
//        fit_compare --site TRUTH.json              (prints "LATITUDE HEIGHT")
// exit: 0 within bounds, 1 outside, 2 unreadable input.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>

using nlohmann::json;

static json load(const char *path)
{
	std::ifstream f(path);
	if (!f) {
		std::cerr << "fit_compare: cannot open " << path << "\n";
		std::exit(2);
	}
	try {
		return json::parse(f);
	} catch (const std::exception &e) {
		std::cerr << "fit_compare: " << path << ": " << e.what() << "\n";
		std::exit(2);
	}
}

int main(int argc, char **argv)
{
	if (argc == 3 && std::string(argv[1]) == "--site") {
		const json t = load(argv[2]);
		std::printf("%.10g %.10g\n", t.at("site").at("latitude_deg").get<double>(),
		            t.at("site").at("height_m").get<double>());
		return 0;
	}
	if (argc != 3 && argc != 5) {
		std::cerr << "usage: fit_compare TRUTH.json CALIB.json [--k K]\n"
		             "       fit_compare --site TRUTH.json\n";
		return 2;
	}
	double k = 3.0;
	if (argc == 5 && std::string(argv[3]) == "--k")
		k = std::atof(argv[4]);
	const json truth = load(argv[1]), cal = load(argv[2]);
	try {
		const json &ta = truth.at("unit").at("accelerometer");
		const json &ca = cal.at("accelerometer");
		if (ta.at("unit") != "g" || ca.at("input_unit") != "g") {
			std::cerr << "fit_compare: expected both in g (truth " << ta.at("unit")
			          << ", calibration " << ca.at("input_unit") << ")\n";
			return 2;
		}
		// The calibration's parameter order (bx by bz sx sy sz theta_yz theta_zx theta_zy).
		const json &order = ca.at("parameter_order");
		const json &sig = ca.at("sigma"), &sjk = ca.at("sigma_jackknife");
		auto value = [](const json &tri, const std::string &name) -> double {
			if (name.size() == 2 && (name[0] == 'b' || name[0] == 's')) {
				const int i = name[1] - 'x';
				return tri.at(name[0] == 'b' ? "bias" : "scale")
				    .at(i)
				    .get<double>();
			}
			if (name.rfind("theta_", 0) == 0)
				return tri.at("misalignment").at(name.substr(6)).get<double>();
			throw std::runtime_error("unknown parameter " + name);
		};
		int bad = 0;
		double worst = 0;
		std::printf("%-10s %14s %14s %11s %11s %8s\n", "parameter", "true", "fitted",
		            "sigma", "sigma_jk", "|d|/s");
		for (size_t i = 0; i < order.size(); i++) {
			const std::string name = order[i].get<std::string>();
			const double tv = value(ta, name), cv = value(ca, name);
			const double s = sig[i].is_number() ? sig[i].get<double>() : NAN;
			const double sj = sjk[i].is_number() ? sjk[i].get<double>() : NAN;
			const double u = std::isfinite(sj) ? std::max(s, sj) : s;
			const double r = std::fabs(cv - tv) / u;
			const bool ok = std::isfinite(r) && r <= k;
			worst = std::max(worst, std::isfinite(r) ? r : INFINITY);
			bad += !ok;
			std::printf("%-10s %14.6e %14.6e %11.3e %11.3e %8.2f %s\n", name.c_str(),
			            tv, cv, s, sj, r, ok ? "ok" : "OUTSIDE");
		}
		const json &fit = ca.at("fit");
		std::printf("poses %d, rms residual %.3e g, converged %s; worst |d|/sigma %.2f "
		            "(bound %.1f)\n",
		            fit.at("poses").get<int>(), fit.at("rms_residual").get<double>(),
		            fit.at("converged").get<bool>() ? "yes" : "no", worst, k);
		if (!fit.at("converged").get<bool>())
			bad++;
		std::printf("fit_compare: %s\n", bad ? "FAILED" : "ok");
		return bad ? 1 : 0;
	} catch (const std::exception &e) {
		std::cerr << "fit_compare: " << e.what() << "\n";
		return 2;
	}
}
