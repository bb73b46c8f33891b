#pragma once

#include <string>
#include <utility>
#include <vector>

namespace obsfm {

// Building blocks of the self-contained HTML reports (no network, no
// libraries): figures are inline SVG or data-URI images.

std::string HtmlEscape(const std::string& text);
std::string Base64(const std::string& bytes);

// The page head (title, style) and its end, which carries a small script
// that checks every figure has drawn (a non-empty box) and records the
// result in body attributes data-figures ("drawn/total"), data-rects and
// data-errors, and on the console only on errors: for headless tests.
std::string HtmlPageStart(const std::string& title);
std::string HtmlPageEnd();

// A titled section with one checked figure; `body` is SVG or an <img>.
std::string HtmlFigure(const std::string& id, const std::string& title,
                       const std::string& body, const std::string& caption);

// An SVG file inline (its XML declaration dropped); "" when unreadable.
std::string InlineSvgFile(const std::string& path);

// Horizontal bars with their values ("12.3 s").
std::string SvgBarChart(const std::vector<std::pair<std::string, double>>& bars,
                        const std::string& unit, const std::string& colour);

}  // namespace obsfm
