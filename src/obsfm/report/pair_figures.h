#pragma once

#include <string>
#include <vector>

#include "obsfm/graph/match_graph.h"
#include "obsfm/priors/image_priors.h"

namespace obsfm {

// Figures are drawn for blocks up to this size (beyond, files get too large
// to look at).
inline constexpr size_t kFigureMaxImages = 20000;

// Footprints over the block, coloured by rig camera, north up (SVG).
void WriteFootprintsSvg(const PriorBlock& block, const std::string& path);

// A match graph drawn over the footprint centres (like the paper's
// Figure 17): faint footprints, edges coloured by weight, vertices (SVG).
void WriteGraphSvg(const PriorBlock& block, const std::vector<GraphEdge>& edges,
                   const std::string& title, const std::string& path);

// The weight matrix (like the paper's Figures 12-14): pixel (i, j) shows the
// weight of edge (i, j) on a colour scale, white where there is none (PNG,
// scaled up for small blocks).
void WriteWeightMatrixPng(size_t num_images,
                          const std::vector<GraphEdge>& edges,
                          const std::string& path);

}  // namespace obsfm
