# The portable vertiport of the DREAM paper (section IV-A), as 14 solid capped cylinders.
# SPEC section 2: pad centres at z = 0.3 (lower layer, top cap at 0.4 m) and z = 1.4 (upper
# layer, bottom cap at 1.3 m); landing points 0.5 m above each pad's top cap.
# Units: metres, world frame, z up. `length` is the full cap-to-cap length along `axis`.
components:
  - {name: base,          kind: base,  center: [0.0, 0.0, 0.05], axis: [0, 0, 1], radius: 0.4, length: 0.1}
  - {name: spine,         kind: spine, center: [0.0, 0.0, 0.8],  axis: [0, 0, 1], radius: 0.1, length: 1.6}
  - {name: frame_lower_x, kind: frame, center: [0.0, 0.0, 0.3],  axis: [1, 0, 0], radius: 0.1, length: 2.0}
  - {name: frame_lower_y, kind: frame, center: [0.0, 0.0, 0.3],  axis: [0, 1, 0], radius: 0.1, length: 2.0}
  - {name: frame_upper_x, kind: frame, center: [0.0, 0.0, 1.4],  axis: [1, 0, 0], radius: 0.1, length: 2.0}
  - {name: frame_upper_y, kind: frame, center: [0.0, 0.0, 1.4],  axis: [0, 1, 0], radius: 0.1, length: 2.0}
  - {name: pad_lower_px,  kind: pad,   center: [1.0, 0.0, 0.3],  axis: [0, 0, 1], radius: 0.2, length: 0.2}
  - {name: pad_lower_nx,  kind: pad,   center: [-1.0, 0.0, 0.3], axis: [0, 0, 1], radius: 0.2, length: 0.2}
  - {name: pad_lower_py,  kind: pad,   center: [0.0, 1.0, 0.3],  axis: [0, 0, 1], radius: 0.2, length: 0.2}
  - {name: pad_lower_ny,  kind: pad,   center: [0.0, -1.0, 0.3], axis: [0, 0, 1], radius: 0.2, length: 0.2}
  - {name: pad_upper_px,  kind: pad,   center: [1.0, 0.0, 1.4],  axis: [0, 0, 1], radius: 0.2, length: 0.2}
  - {name: pad_upper_nx,  kind: pad,   center: [-1.0, 0.0, 1.4], axis: [0, 0, 1], radius: 0.2, length: 0.2}
  - {name: pad_upper_py,  kind: pad,   center: [0.0, 1.0, 1.4],  axis: [0, 0, 1], radius: 0.2, length: 0.2}
  - {name: pad_upper_ny,  kind: pad,   center: [0.0, -1.0, 1.4], axis: [0, 0, 1], radius: 0.2, length: 0.2}

# Mission points above the pads: lower pads z = 0.4 + 0.5, upper pads z = 1.5 + 0.5.
landing_points:
  - {pad: pad_lower_px, point: [1.0, 0.0, 0.9]}
  - {pad: pad_lower_nx, point: [-1.0, 0.0, 0.9]}
  - {pad: pad_lower_py, point: [0.0, 1.0, 0.9]}
  - {pad: pad_lower_ny, point: [0.0, -1.0, 0.9]}
  - {pad: pad_upper_px, point: [1.0, 0.0, 2.0]}
  - {pad: pad_upper_nx, point: [-1.0, 0.0, 2.0]}
  - {pad: pad_upper_py, point: [0.0, 1.0, 2.0]}
  - {pad: pad_upper_ny, point: [0.0, -1.0, 2.0]}

# Entry/exit region A: 3 m x 3 m at z = 4.5, a 4 x 4 grid of points with 1 m spacing
# (x, y in {-1.5, -0.5, 0.5, 1.5}); SPEC section 2 [choice].
region_a: {center: [0.0, 0.0, 4.5], size_x: 3.0, size_y: 3.0, grid_x: 4, grid_y: 4}
