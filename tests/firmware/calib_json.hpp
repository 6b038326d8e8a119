// Calibration files for the firmware tests, in the grammar adisd reads (the same
// as mpcal writes: common/formats/README.md).
#ifndef MPCAL_TESTS_FIRMWARE_CALIB_JSON_HPP
#define MPCAL_TESTS_FIRMWARE_CALIB_JSON_HPP

#include <string>

// What every triad carries besides the model: the uncertainty and the fit summary,
// which adisd checks for form (the grammar requires them) but does not apply.
inline std::string uncertainty_json()
{
	std::string nine = "[1e-4,1e-4,1e-4,1e-4,1e-4,1e-4,1e-4,1e-4,1e-4]";
	std::string cov = "[";
	for (int r = 0; r < 9; r++)
		cov += std::string(r ? "," : "") + "[0,0,0,0,0,0,0,0,0]";
	cov += "]";
	return "   \"parameter_order\": "
	       "[\"bx\",\"by\",\"bz\",\"sx\",\"sy\",\"sz\",\"theta_yz\",\"theta_zx\",\"theta_zy\"],"
	       "\n   \"covariance\": " +
	       cov + ",\n   \"sigma\": " + nine + ", \"sigma_jackknife\": " + nine +
	       ",\n"
	       "   \"fit\": {\"poses\": 39, \"iterations\": 5, \"rms_residual\": 0.001, "
	       "\"gravity\": 9.80, \"converged\": true}";
}

// A file with one accelerometer triad of the given bias (g) and no other error.
inline std::string accel_bias_calibration(const std::string &created, const std::string &bias)
{
	return "{\"format\": \"mpcal-calibration\", \"version\": 1, \"created\": \"" + created +
	       "\", \"sensor\": {},\n"
	       "\"accelerometer\": {\"model\": \"eq10\", \"input_unit\": \"g\", "
	       "\"output_unit\": \"g\",\n"
	       "\"bias\": " +
	       bias +
	       ", \"scale\": [0, 0, 0], \"misalignment\": {\"yz\": 0, \"zx\": 0, \"zy\": 0},\n" +
	       uncertainty_json() + "}}\n";
}

#endif
