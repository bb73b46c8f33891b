#pragma once

#include <string>

namespace obsfm {

// eval.html from eval.json (see obsfm eval): the comparison table like the
// paper's Tables 2 and 3, bars of pairs, matching time, images oriented and
// pose error per method (Figure 16), and the R_o / R_w sweeps (Figures 9
// and 11) when present. Self-contained, checked like report.html.
void WriteEvalReport(const std::string& eval_json, const std::string& path);

}  // namespace obsfm
