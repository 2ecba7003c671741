// Per-marker weights w_i of the energies (eqs. 1–2) from a small text file.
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

}  // namespace keypose::pause
