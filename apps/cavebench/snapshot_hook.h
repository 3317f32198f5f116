// The snapshot renderer for runs started from the CLI (`run`, `run-cell`): the render module sits
// above sim, so the app joins them. One OSMesa renderer per process, created at the first snapshot
// (the world's mesh is uploaded once).
#pragma once

#include <memory>

#include "mapping/occupancy_map.h"
#include "render/renderer.h"
#include "sim/mission.h"

namespace cb::cli {

inline sim::SnapshotHook MakeSnapshotHook() {
  auto renderer = std::make_shared<std::unique_ptr<render::Renderer>>();
  return [renderer](const sim::SnapshotContext& ctx) {
    if (!*renderer) {
      *renderer = std::make_unique<render::Renderer>();
      (*renderer)->SetWorld(*ctx.world);
    }
    render::RenderOptions opts;
    if (ctx.outputs) {
      opts.width_px = ctx.outputs->snapshot_width_px;
      opts.height_px = ctx.outputs->snapshot_height_px;
      opts.view = ctx.outputs->snapshot_view;
    }
    (*renderer)->Snapshot(&ctx.map->tree(), *ctx.trajectory, *ctx.trajectory_t_s, ctx.frontiers, opts,
                          ctx.png_path.string());
  };
}

}  // namespace cb::cli
