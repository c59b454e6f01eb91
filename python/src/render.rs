//! The depth image as a picture: Gymnasium's `rgb_array` render is `(height, width, 3)`
//! bytes, each pixel grey at 255 × depth (black at the camera, white at range or beyond).

/// RGB bytes of a row-major depth image in [0, 1] (out-of-range values are clamped).
pub fn depth_rgb(depth: &[f32]) -> Vec<u8> {
    depth
        .iter()
        .flat_map(|d| {
            let v = if d.is_finite() {
                d.clamp(0.0, 1.0)
            } else {
                1.0
            };
            [(v * 255.0).round() as u8; 3]
        })
        .collect()
}
