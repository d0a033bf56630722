//! The built-in depth-edge localizer as a shared library (`libdepth_edge.so`), exported with the
//! SDK's macro: the host can load it from a path exactly as it loads third-party plugins, which
//! is how the tests prove that linked-in and loaded plugins behave the same.

use planner_depth_edge::DepthEdge;

planner_sdk::export_plugin! {
    kind: localizer,
    name: "depth-edge",
    version: env!("CARGO_PKG_VERSION"),
    schema: r#"{"type": "object", "description": "See planner_depth_edge::Config: mode, raster_start_mm, segment_mm, segments, section_mm, lateral_range_mm, search_mm, perpendicular_*, max_range_mm, max_tilt_deg, min_edge_points, min_ahead_points, max_line_residual_mm, max_edge_sigma_mm, max_missing_fraction, min_inlier_fraction"}"#,
    docs: "Depth-edge localization: distance and skew to the parallel plate edge and distance to the edge ahead from one depth frame (robust mode or the paper's raster).",
    plugin: DepthEdge,
    create: DepthEdge::from_config_json,
}
