#include "obsfm/report/html_page.h"

#include <fmt/format.h>

#include <algorithm>

#include "obsfm/util/text_file.h"

namespace obsfm {
namespace {

// Checks that run in the page: every figure has a non-empty drawn box; the
// result goes into body data attributes and the console.
const char kCheckScript[] = R"(<script>
(function () {
  var errors = [];
  window.addEventListener('error', function (e) { errors.push(String(e.message)); });
  window.addEventListener('load', function () {
    var figures = document.querySelectorAll('figure.fig');
    var drawn = 0, rects = [];
    figures.forEach(function (f) {
      var el = f.querySelector('svg, img');
      var r = el ? el.getBoundingClientRect() : null;
      var ok = r && r.width > 10 && r.height > 10 &&
               (el.tagName.toLowerCase() !== 'img' || (el.complete && el.naturalWidth > 0));
      if (ok) { drawn++; } else { errors.push('figure ' + f.id + ' not drawn'); }
      if (r) rects.push(f.id + ':' + Math.round(r.left + window.scrollX) + ',' +
                        Math.round(r.top + window.scrollY) + ',' +
                        Math.round(r.width) + ',' + Math.round(r.height));
    });
    document.body.setAttribute('data-figures', drawn + '/' + figures.length);
    document.body.setAttribute('data-rects', rects.join(';'));
    document.body.setAttribute('data-errors', errors.join('; '));
    if (errors.length) console.error('report: ' + errors.join('; '));
  });
})();
</script>
)";

}  // namespace

std::string Base64(const std::string& bytes) {
  static const char* kTable =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const uint32_t v = (uint8_t(bytes[i]) << 16) |
                       (uint8_t(bytes[i + 1]) << 8) | uint8_t(bytes[i + 2]);
    out += kTable[v >> 18];
    out += kTable[(v >> 12) & 63];
    out += kTable[(v >> 6) & 63];
    out += kTable[v & 63];
  }
  if (i + 1 == bytes.size()) {
    const uint32_t v = uint8_t(bytes[i]) << 16;
    out += kTable[v >> 18];
    out += kTable[(v >> 12) & 63];
    out += "==";
  } else if (i + 2 == bytes.size()) {
    const uint32_t v = (uint8_t(bytes[i]) << 16) | (uint8_t(bytes[i + 1]) << 8);
    out += kTable[v >> 18];
    out += kTable[(v >> 12) & 63];
    out += kTable[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

std::string HtmlEscape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

// A figure block of the page; `id` names it for the checks.
std::string HtmlFigure(const std::string& id, const std::string& title,
                       const std::string& body, const std::string& caption) {
  return fmt::format(
      "<section><h2>{}</h2><figure class=\"fig\" id=\"{}\">{}<figcaption>{}"
      "</figcaption></figure></section>\n",
      HtmlEscape(title), id, body, HtmlEscape(caption));
}

std::string SvgBarChart(const std::vector<std::pair<std::string, double>>& bars,
                        const std::string& unit, const std::string& colour) {
  const double row = 22, label_w = 230, width = 900;
  const double height = 20 + row * bars.size();
  double top = 0;
  for (const auto& [n, v] : bars) top = std::max(top, v);
  if (!(top > 0)) top = 1;
  std::string svg = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\" "
      "viewBox=\"0 0 {} {}\"><rect width=\"100%\" height=\"100%\" "
      "fill=\"white\"/>",
      width, height, width, height);
  for (size_t i = 0; i < bars.size(); ++i) {
    const double y = 10 + row * i;
    const double w = (width - label_w - 110) * bars[i].second / top;
    svg += fmt::format(
        "<text x=\"{}\" y=\"{:.1f}\" font-family=\"sans-serif\" "
        "font-size=\"12\" text-anchor=\"end\">{}</text>"
        "<rect x=\"{}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{}\" "
        "fill=\"{}\"/><text x=\"{:.1f}\" y=\"{:.1f}\" "
        "font-family=\"sans-serif\" font-size=\"12\">{:.3g} {}</text>",
        label_w - 6, y + 14, HtmlEscape(bars[i].first), label_w, y + 3,
        std::max(1.0, w), row - 6, colour, label_w + std::max(1.0, w) + 6,
        y + 14, bars[i].second, unit);
  }
  return svg + "</svg>";
}

std::string InlineSvgFile(const std::string& path) {
  std::string svg;
  try {
    svg = ReadFileBytes(path);
  } catch (const std::exception&) {
    return "";
  }
  const size_t start = svg.find("<svg");
  return start == std::string::npos ? "" : svg.substr(start);
}

std::string HtmlPageStart(const std::string& title) {
  return fmt::format(
      "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
      "<title>{}</title><style>"
      "body{{font-family:sans-serif;margin:24px;max-width:1000px;color:#222}}"
      "table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:"
      "4px 10px;text-align:left}}figure{{margin:0}}figure svg,figure img{{"
      "max-width:100%;height:auto;border:1px solid #ddd}}figcaption{{color:"
      "#555;font-size:13px;margin-top:4px}}h2{{margin-top:32px}}</style>"
      "</head><body>\n<h1>{}</h1>\n",
      HtmlEscape(title), HtmlEscape(title));
}

std::string HtmlPageEnd() {
  return std::string(kCheckScript) + "</body></html>\n";
}

}  // namespace obsfm
