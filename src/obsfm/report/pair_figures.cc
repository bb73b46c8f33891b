#include "obsfm/report/pair_figures.h"

#include <fmt/format.h>

#include <algorithm>
#include <iterator>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "obsfm/util/text_file.h"

namespace obsfm {
namespace {

const char* const kCameraColors[] = {"#1f77b4", "#d62728", "#2ca02c",
                                     "#ff7f0e", "#9467bd", "#8c564b",
                                     "#e377c2", "#17becf"};

// Maps ground coordinates (ENU) to SVG pixels, north up, with a margin.
class SvgCanvas {
 public:
  SvgCanvas(const Box2& extent, double width_px) {
    const double margin =
        0.03 * std::max(extent.Width(), extent.Height()) + 1e-6;
    min_ = extent.min - Eigen::Vector2d(margin, margin);
    const Eigen::Vector2d size =
        extent.max - extent.min + Eigen::Vector2d(2 * margin, 2 * margin);
    scale_ = width_px / size.x();
    width_ = width_px;
    height_ = size.y() * scale_ + 40;  // room for the title
  }
  double X(const Eigen::Vector2d& p) const {
    return (p.x() - min_.x()) * scale_;
  }
  double Y(const Eigen::Vector2d& p) const {
    return height_ - (p.y() - min_.y()) * scale_;
  }
  std::string Header(const std::string& title) const {
    return fmt::format(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{:.0f}\" "
        "height=\"{:.0f}\" viewBox=\"0 0 {:.0f} {:.0f}\">\n"
        "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
        "<text x=\"10\" y=\"24\" font-family=\"sans-serif\" "
        "font-size=\"16\">{}</text>\n",
        width_, height_, width_, height_, title);
  }
  std::string Polygon(const ConvexPolygon& polygon, const char* style) const {
    std::string points;
    for (const auto& v : polygon.vertices) {
      fmt::format_to(std::back_inserter(points), "{:.1f},{:.1f} ", X(v), Y(v));
    }
    return fmt::format("<polygon points=\"{}\" {}/>\n", points, style);
  }

 private:
  Eigen::Vector2d min_;
  double scale_ = 1, width_ = 0, height_ = 0;
};

Box2 Extent(const PriorBlock& block) {
  Box2 extent = block.FootprintExtent();
  if (extent.IsEmpty()) {
    extent = Box2::Empty();
    for (const auto& image : block.images) {
      extent.Extend(Eigen::Vector2d(image.pose.center.head<2>()));
    }
  }
  return extent;
}

// Viridis-like ramp from dark blue (0) to yellow (1).
std::string WeightColor(double w) {
  w = std::clamp(w, 0.0, 1.0);
  const int r = static_cast<int>(68 + w * (253 - 68));
  const int g = static_cast<int>(1 + w * (231 - 1));
  const int b = static_cast<int>(84 + w * (37 - 84));
  return fmt::format("#{:02x}{:02x}{:02x}", r, g, b);
}

}  // namespace

void WriteFootprintsSvg(const PriorBlock& block, const std::string& path) {
  const SvgCanvas canvas(Extent(block), 1200);
  std::string svg =
      canvas.Header(fmt::format("footprints: {} images, {} rig camera(s)",
                                block.images.size(), block.rig.cameras.size()));
  for (size_t c = 0; c < block.rig.cameras.size(); ++c) {
    fmt::format_to(std::back_inserter(svg),
                   "<text x=\"{}\" y=\"24\" font-family=\"sans-serif\" "
                   "font-size=\"14\" fill=\"{}\">{}</text>\n",
                   500 + 90 * c, kCameraColors[c % 8], block.rig.cameras[c].id);
  }
  for (const auto& image : block.images) {
    if (!image.footprint.valid) continue;
    const char* color = kCameraColors[image.camera % 8];
    svg += canvas.Polygon(
        image.footprint.polygon,
        fmt::format("fill=\"{}\" fill-opacity=\"0.04\" stroke=\"{}\" "
                    "stroke-opacity=\"0.5\" stroke-width=\"0.6\"",
                    color, color)
            .c_str());
  }
  svg += "</svg>\n";
  WriteFileAtomically(path, svg);
}

void WriteGraphSvg(const PriorBlock& block, const std::vector<GraphEdge>& edges,
                   const std::string& title, const std::string& path) {
  const SvgCanvas canvas(Extent(block), 1200);
  std::string svg = canvas.Header(title);
  for (const auto& image : block.images) {
    if (!image.footprint.valid) continue;
    svg += canvas.Polygon(
        image.footprint.polygon,
        "fill=\"none\" stroke=\"#bbbbbb\" stroke-opacity=\"0.3\" "
        "stroke-width=\"0.5\"");
  }
  float max_weight = 0;
  for (const auto& e : edges) max_weight = std::max(max_weight, e.weight);
  for (const auto& e : edges) {
    const Eigen::Vector2d& a = block.images[e.i].footprint.center;
    const Eigen::Vector2d& b = block.images[e.j].footprint.center;
    fmt::format_to(
        std::back_inserter(svg),
        "<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" "
        "stroke=\"{}\" stroke-width=\"1\"/>\n",
        canvas.X(a), canvas.Y(a), canvas.X(b), canvas.Y(b),
        WeightColor(max_weight > 0 ? e.weight / max_weight : 1.0));
  }
  for (const auto& image : block.images) {
    const Eigen::Vector2d& c = image.footprint.center;
    fmt::format_to(
        std::back_inserter(svg),
        "<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"2\" fill=\"{}\"/>\n",
        canvas.X(c), canvas.Y(c), kCameraColors[image.camera % 8]);
  }
  svg += "</svg>\n";
  WriteFileAtomically(path, svg);
}

void WriteWeightMatrixPng(size_t n, const std::vector<GraphEdge>& edges,
                          const std::string& path) {
  if (n == 0) return;
  // Large blocks: one pixel per bin of images, showing the bin's strongest
  // edge, so the picture stays under 2000 x 2000.
  const size_t bin = (n + 1999) / 2000;
  const int m = static_cast<int>((n + bin - 1) / bin);
  const int cell = std::max(1, 800 / m);
  cv::Mat weights(m, m, CV_8UC1, cv::Scalar(0));
  cv::Mat present(m, m, CV_8UC1, cv::Scalar(0));
  float max_weight = 0;
  for (const auto& e : edges) max_weight = std::max(max_weight, e.weight);
  for (const auto& e : edges) {
    const int a = static_cast<int>(e.i / bin), b = static_cast<int>(e.j / bin);
    const auto value = static_cast<uchar>(
        std::clamp(255.0f * (max_weight > 0 ? e.weight / max_weight : 1.0f),
                   0.0f, 255.0f));
    for (const auto& [r, c] : {std::pair{a, b}, std::pair{b, a}}) {
      weights.at<uchar>(r, c) = std::max(weights.at<uchar>(r, c), value);
      present.at<uchar>(r, c) = 255;
    }
  }
  cv::Mat colored;
  cv::applyColorMap(weights, colored, cv::COLORMAP_VIRIDIS);
  colored.setTo(cv::Scalar(255, 255, 255), present == 0);
  cv::Mat scaled;
  cv::resize(colored, scaled, cv::Size(m * cell, m * cell), 0, 0,
             cv::INTER_NEAREST);
  if (!cv::imwrite(path, scaled)) {
    throw std::runtime_error("cannot write " + path);
  }
}

}  // namespace obsfm
