// Per-marker weights w_i of the energies (eqs. 2–3) from a small text file.
#pragma once

#include <string>
#include <vector>

namespace keypose::pause {

/// Reads "name,weight" (or "name weight") lines; '#' starts a comment; blank lines are skipped.
/// Markers the file does not list get `default_weight`. Returns one weight per name in `names`.
/// Throws InputError naming the file and line for a malformed line, a negative or non-finite
/// weight, a name that is not a marker of the motion, or a name listed twice.
std::vector<double> read_weights(const std::string& path, const std::vector<std::string>& names,
                                 double default_weight = 1.0);

/// Names of the weight presets: "uniform", "extremities".
const std::vector<std::string>& weight_presets();

/// Weights of a preset, one per name in `names`: "uniform" — every marker 1; "extremities" —
/// hands, feet and head 2, the rest 1, the parts found by name (LFHD, Head, Nose; LWRA, RFIN,
/// LeftHand, rhand, Wrist; LANK, LHEE, RTOE, LeftFoot, ltoes, R.Heel, …). Throws OptionError for
/// an unknown preset, InputError when "extremities" finds none of these parts in `names`.
std::vector<double> preset_weights(const std::string& preset, const std::vector<std::string>& names);

}  // namespace keypose::pause
