// The `render:` options block: image size, views, what is drawn and how. One struct is the C++
// options and the YAML schema (core/options.h); `cavebench render` fills it from its flags, and the
// scenario's `outputs:` block can carry it for snapshots during a run.
#pragma once

#include <string>

#include "core/options.h"

namespace cb::render {

struct RenderOptions {
  /// Size of one view (px). "both" views and side-by-side runs tile several of them.
  int width_px = 800;
  int height_px = 600;
  /// "top" (orthographic from above, ceiling cut away), "perspective" (three-quarter), or "both"
  /// (the two side by side).
  std::string view = "top";
  /// Cut away everything above the trajectory's highest point plus this margin (m), so the view
  /// from above looks into the cave. Ignored when cut_ceiling is false.
  double ceiling_margin_m = 1.0;
  bool cut_ceiling = true;
  /// Skip triangles seen from their back (from outside the cave: the generator winds triangles
  /// facing the free space), so that even the perspective view looks through the near walls.
  bool cull_back_faces = true;
  bool show_mesh = true;        // the cave mesh, grey, shaded by its face normals
  bool show_voxels = true;      // occupied voxels of the map, coloured by height (viridis)
  bool show_frontiers = true;   // frontier points (orange)
  bool show_trajectory = true;  // the path flown, coloured by time (blue -> red -> yellow)
  bool show_markers = true;     // start (green) and current position (red)
  /// Line width of the trajectory (px); it gets a black outline 2 px wider.
  double line_width_px = 3.0;
  /// Frontier point size (px) and start / current marker size (px).
  double frontier_size_px = 3.0;
  double marker_size_px = 11.0;
  /// Perspective view: camera azimuth from +x (deg, counter-clockwise), elevation (deg), vertical
  /// field of view (deg).
  double azimuth_deg = -60.0;
  double elevation_deg = 50.0;
  double fov_deg = 40.0;
  /// At most this many occupied voxels are drawn (the lowest-keyed ones past it are dropped with
  /// a warning); bounds the vertex memory (12 vertices of 16 bytes per voxel).
  int max_voxels = 2000000;

  template <class V>
  void Visit(V& v) {
    v("width_px", width_px, "image width of one view (px)", Check::Range(16, 8192));
    v("height_px", height_px, "image height of one view (px)", Check::Range(16, 8192));
    v("view", view, "which view", Check::OneOf({"top", "perspective", "both"}));
    v("ceiling_margin_m", ceiling_margin_m, "cut height above the trajectory's top (m)", Check::Any());
    v("cut_ceiling", cut_ceiling, "clip everything above the cut height");
    v("cull_back_faces", cull_back_faces, "skip triangles seen from behind");
    v("show_mesh", show_mesh, "draw the cave mesh");
    v("show_voxels", show_voxels, "draw occupied voxels coloured by height");
    v("show_frontiers", show_frontiers, "draw frontier points");
    v("show_trajectory", show_trajectory, "draw the trajectory coloured by time");
    v("show_markers", show_markers, "mark start and current position");
    v("line_width_px", line_width_px, "trajectory line width (px)", Check::Range(1, 32));
    v("frontier_size_px", frontier_size_px, "frontier point size (px)", Check::Range(1, 64));
    v("marker_size_px", marker_size_px, "start / current marker size (px)", Check::Range(1, 64));
    v("azimuth_deg", azimuth_deg, "perspective camera azimuth (deg)", Check::Range(-360, 360));
    v("elevation_deg", elevation_deg, "perspective camera elevation (deg)", Check::Range(1, 89));
    v("fov_deg", fov_deg, "perspective vertical field of view (deg)", Check::Range(5, 120));
    v("max_voxels", max_voxels, "most occupied voxels drawn", Check::Range(0, 50000000));
  }
};

}  // namespace cb::render
