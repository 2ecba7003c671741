// The paper's figures as standalone SVG files (SVG 1.1), for papers and slides.
//
//   timeline.svg               Fig. 1 top: E_G, E_L, thresholds, beats, pause candidates, keyposes
//   keyposes.svg               Fig. 1 middle: one stick figure per keypose, heading removed
//   latent_keyposes.svg        Fig. 2: the keyposes alone in the keypose basis (z1, z2, z3)
//   latent_keypose_basis.svg   Fig. 3: the whole motion in the keypose basis, keyposes marked
//   latent_uniform_basis.svg   Fig. 4: the same in the uniform basis
//
// Figures are pictures only: they read the analysis and never change a number of it. Long
// motions stay compact: energy curves keep their minimum and maximum per pixel column, latent
// trajectories drop the frames that lie within a fraction of a pixel of the line drawn.
#pragma once

#include <vector>

#include "keypose/pipeline/analyze.hpp"
#include "keypose/report/write.hpp"

namespace keypose::report {

/// How the figures look. Lengths are SVG user units (px at 96 dpi: 900 px ≈ 9.4 in wide).
struct FigureOptions {
  double width_px = 900;            ///< width of every figure; [300, 4000]
  double timeline_height_px = 330;  ///< height of timeline.svg; [150, 4000]
  double latent_height_px = 620;    ///< height of the three latent plots; [200, 4000]
  /// Width of one stick figure's cell in keyposes.svg; the gallery fills rows of width_px with
  /// as many cells as fit, and grows downwards (one figure per keypose, always). [40, 1000]
  double gallery_cell_px = 112;
  double font_px = 13;  ///< size of labels; titles are 1.15× this. [6, 40]
  /// A visible heading naming the figure and the motion (off for a paper whose caption says it;
  /// the invisible <title> element is always there).
  bool titles = true;
  /// Energy curves: when the motion has more frames than twice the plot's pixel columns, keep
  /// only the minimum and maximum of each column (the curve drawn is the same to the pixel).
  bool decimate = true;
  /// Latent trajectories (Figs. 3–4) are simplified (Douglas–Peucker) so that every frame left
  /// out lies within this distance (px) of the line drawn: the picture differs by less than the
  /// line's own width. 0 draws a vertex for every frame. [0, 10]
  double trajectory_tolerance_px = 0.3;
  /// View of the 3-D plots: a fixed orthographic view from azimuth (about z3, from the z1 axis
  /// towards z2) and elevation (above the z1–z2 plane), degrees. Azimuth [-360, 360], elevation
  /// [-90, 90].
  double azimuth_deg = 50;
  double elevation_deg = 22;
  /// Throws OptionError naming the option and its range.
  void validate() const;
};

/// The five figures of an analysis as SVG documents, each named for the folder DIR/figures/
/// ("timeline.svg", "keyposes.svg", "latent_keyposes.svg", "latent_keypose_basis.svg",
/// "latent_uniform_basis.svg"; names without the folder), in that order. A figure whose data is
/// missing (no keypose, no keypose basis, fewer than 2 keyposes, d < 3, …) is still returned,
/// showing "not available: " and the reason. Throws OptionError for invalid options.
std::vector<ExtraFile> figures_svg(const pipeline::AnalyzeResult& result,
                                   const FigureOptions& options = {});

}  // namespace keypose::report
