#pragma once

#include <string>

namespace obsfm {

// report.html of a workspace: one self-contained file (inline SVG, images as
// data URIs, no network): summary, time per stage, footprints, the match
// graph and its weight matrix, per-image reprojection errors, a top view of
// the points with the cameras, and the GCP residual map. Figures whose data
// the workspace lacks are left out. A small inline script checks that every
// figure has drawn (non-empty box) and records the result in the page
// (body data-figures, data-errors) for headless tests.
void WriteRunReport(const std::string& workspace, const std::string& path);

}  // namespace obsfm
