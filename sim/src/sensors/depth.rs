//! The depth camera at the robot's nose: analytic ray casting against the pipe's inner wall.
//!
//! # Camera frame
//!
//! The camera looks along its local **+x** axis. Image columns run from left (**+y**) to
//! right (**−y**), rows from top (**+z**) to bottom (**−z**); images are stored row-major with
//! row 0 on top, so pixel `(row, col)` is `out[row * width + col]`. The model is a pinhole
//! with square pixels: `fov_deg` is the horizontal field of view, the vertical one follows
//! from the aspect ratio (`tan(v/2) = tan(h/2) · height / width`). Ray directions go through
//! pixel centres.
//!
//! # Pixel values
//!
//! Each pixel holds the Euclidean distance along its ray (not the z-depth) to the first
//! intersection with the pipe's inner wall, normalised as `clamp(d, near, range) / range`:
//! 1 means nothing within range; distances below `near_m` saturate at `near_m / range`
//! (the sensor's minimum range). Values are always finite and within [0, 1], also for a
//! camera outside the pipe or with a non-finite pose (such a pose reads 1 everywhere).
//!
//! # Geometry
//!
//! The wall is the union of the segments' surfaces: each straight is a cylinder of the
//! pipe's inner radius clipped to its axial interval (the first straight is unbounded
//! backwards, the last one forwards: the pipe stays open beyond the network), each bend a
//! quarter torus clipped to its 90° wedge. Rays are intersected exactly (quadratic for
//! cylinders, quartic for tori, solved in f64 by bracketed Newton iteration between the
//! critical points of the quartic; glam's `DVec3` and `DMat3`, the f64 twins of rapier's own
//! vector types), and only segments whose bounding volume lies within range of the camera are
//! tested.

use crate::pipe::{PipeNetwork, SegmentShape};
use glam::{DMat3, DVec3};
use rapier3d::math::{Pose, Real, Rotation, Vector};
use serde::{Deserialize, Serialize};

/// Largest accepted image side in pixels.
pub const MAX_IMAGE_SIDE: usize = 1024;

/// Intrinsics of the depth camera.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DepthCameraConfig {
    /// Image width in pixels.
    pub width: usize,
    /// Image height in pixels.
    pub height: usize,
    /// Horizontal field of view in degrees (the vertical one follows from the aspect ratio).
    pub fov_deg: Real,
    /// Maximum range in metres; farther surfaces (or none) read 1.
    pub range_m: Real,
    /// Minimum range in metres; closer surfaces read `near_m / range_m`.
    pub near_m: Real,
}

impl Default for DepthCameraConfig {
    fn default() -> Self {
        Self {
            width: 32,
            height: 32,
            fov_deg: 90.0,
            range_m: 1.0,
            near_m: 0.0,
        }
    }
}

/// Why a depth camera configuration is refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DepthCameraError {
    /// The image width or height is zero or above [`MAX_IMAGE_SIDE`].
    #[error("depth camera {side} {value} must be between 1 and {MAX_IMAGE_SIDE} pixels")]
    ImageSide {
        /// `width` or `height`.
        side: &'static str,
        /// The size given.
        value: usize,
    },
    /// The horizontal field of view is not strictly between 0 and 180 degrees.
    #[error("depth camera fov_deg {fov_deg} must be strictly between 0 and 180 degrees")]
    FieldOfView {
        /// The field of view given.
        fov_deg: Real,
    },
    /// The aspect ratio makes the vertical field of view reach 179 degrees.
    #[error(
        "depth camera vertical field of view {vertical_deg:.1}° (from fov_deg {fov_deg} and \
         aspect {width}x{height}) must stay below 179 degrees"
    )]
    VerticalFieldOfView {
        /// The vertical field of view that follows.
        vertical_deg: Real,
        /// The horizontal field of view given.
        fov_deg: Real,
        /// Image width.
        width: usize,
        /// Image height.
        height: usize,
    },
    /// The maximum range is not positive.
    #[error("depth camera range_m {range_m} must be > 0")]
    Range {
        /// The range given.
        range_m: Real,
    },
    /// The minimum range is negative or not below the maximum.
    #[error("depth camera near_m {near_m} must be >= 0 and below range_m {range_m}")]
    Near {
        /// The minimum range given.
        near_m: Real,
        /// The maximum range.
        range_m: Real,
    },
}

impl DepthCameraConfig {
    /// Checks the configuration; returns what is wrong otherwise.
    pub fn validate(&self) -> Result<(), DepthCameraError> {
        for (side, value) in [("width", self.width), ("height", self.height)] {
            if value == 0 || value > MAX_IMAGE_SIDE {
                return Err(DepthCameraError::ImageSide { side, value });
            }
        }
        if !(self.fov_deg.is_finite() && self.fov_deg > 0.0 && self.fov_deg < 180.0) {
            return Err(DepthCameraError::FieldOfView {
                fov_deg: self.fov_deg,
            });
        }
        let vertical_deg = self.vertical_fov_deg();
        if !(vertical_deg.is_finite() && vertical_deg < 179.0) {
            return Err(DepthCameraError::VerticalFieldOfView {
                vertical_deg,
                fov_deg: self.fov_deg,
                width: self.width,
                height: self.height,
            });
        }
        if !(self.range_m.is_finite() && self.range_m > 0.0) {
            return Err(DepthCameraError::Range {
                range_m: self.range_m,
            });
        }
        if !(self.near_m.is_finite() && self.near_m >= 0.0 && self.near_m < self.range_m) {
            return Err(DepthCameraError::Near {
                near_m: self.near_m,
                range_m: self.range_m,
            });
        }
        Ok(())
    }

    /// Vertical field of view in degrees, from the horizontal one and the aspect ratio.
    pub fn vertical_fov_deg(&self) -> Real {
        let half = (self.fov_deg.to_radians() * 0.5).tan();
        let aspect = self.height as Real / self.width.max(1) as Real;
        2.0 * (half * aspect).atan().to_degrees()
    }

    /// Number of pixels (`width · height`).
    pub fn pixels(&self) -> usize {
        self.width * self.height
    }
}

/// A depth camera with its per-pixel ray directions precomputed in the camera frame.
#[derive(Clone, Debug, PartialEq)]
pub struct DepthCamera {
    config: DepthCameraConfig,
    /// Unit ray directions in the camera frame, row-major.
    rays: Vec<DVec3>,
}

impl DepthCamera {
    /// Builds a camera; fails with the reason if the configuration is invalid.
    pub fn new(config: DepthCameraConfig) -> Result<Self, DepthCameraError> {
        config.validate()?;
        let (w, h) = (config.width, config.height);
        // Half-width of the image plane at unit distance; square pixels.
        let half = (config.fov_deg as f64).to_radians() * 0.5;
        let pitch = 2.0 * half.tan() / w as f64;
        let mut rays = Vec::with_capacity(w * h);
        for row in 0..h {
            let v = (row as f64 + 0.5 - h as f64 * 0.5) * pitch;
            for col in 0..w {
                let u = (col as f64 + 0.5 - w as f64 * 0.5) * pitch;
                rays.push(DVec3::new(1.0, -u, -v).normalize());
            }
        }
        Ok(Self { config, rays })
    }

    /// The camera's configuration.
    pub fn config(&self) -> &DepthCameraConfig {
        &self.config
    }

    /// Unit direction of pixel `(row, col)`'s ray in the camera frame.
    pub fn ray_direction(&self, row: usize, col: usize) -> Vector {
        self.rays[row * self.config.width + col].as_vec3()
    }

    /// Renders the depth image seen from `camera_pose` (camera frame to world) into `out`
    /// (row-major, row 0 on top, values in [0, 1], see the module docs).
    ///
    /// # Panics
    ///
    /// If `out.len()` differs from `width · height`.
    pub fn render(&self, scene: &DepthScene, camera_pose: &Pose, out: &mut [f32]) {
        assert_eq!(
            out.len(),
            self.config.pixels(),
            "depth image buffer must hold width*height = {} values",
            self.config.pixels()
        );
        let range = self.config.range_m as f64;
        let near = self.config.near_m as f64;
        let Some(view) = scene.view(camera_pose, range) else {
            out.fill(1.0);
            return;
        };
        for (px, dir) in out.iter_mut().zip(&self.rays) {
            *px = match view.cast(*dir, range) {
                Some(t) => (t.clamp(near, range) / range) as f32,
                None => 1.0,
            };
        }
    }

    /// Convenience: builds the [`DepthScene`] of `network` and renders it. Prefer building
    /// the scene once and calling [`DepthCamera::render`] when rendering repeatedly.
    pub fn render_network(&self, network: &PipeNetwork, camera_pose: &Pose, out: &mut [f32]) {
        self.render(&DepthScene::new(network), camera_pose, out);
    }

    /// Renders into a new vector.
    pub fn render_vec(&self, scene: &DepthScene, camera_pose: &Pose) -> Vec<f32> {
        let mut out = vec![0.0; self.config.pixels()];
        self.render(scene, camera_pose, &mut out);
        out
    }
}

/// The wall of one segment, in the segment's local frame.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Surface {
    /// Cylinder about local x, clipped to `x_min..=x_max` (infinite for open ends).
    Tube { x_min: f64, x_max: f64 },
    /// Quarter torus: centre of curvature at local (0, 0, `bend_radius`), revolving about
    /// local y, clipped to the wedge x ≥ 0, z ≤ `bend_radius`.
    Torus { bend_radius: f64 },
}

/// Per-segment data for ray casting, precomputed once per network.
#[derive(Clone, Copy, Debug, PartialEq)]
struct SceneSegment {
    surface: Surface,
    /// World-to-local rotation.
    world_to_local: DMat3,
    /// Origin of the local frame in world coordinates.
    origin: DVec3,
    /// Bounding sphere in the local frame (tori only; tubes are culled as capsules).
    sphere_centre: DVec3,
    sphere_radius: f64,
}

/// A pipe network prepared for ray casting: per-segment frames, surfaces and bounds.
#[derive(Clone, Debug, PartialEq)]
pub struct DepthScene {
    radius: f64,
    segments: Vec<SceneSegment>,
}

/// Tolerance on the clipping of surfaces at segment seams (m).
const SEAM_EPS: f64 = 1e-9;

impl DepthScene {
    /// Prepares `network` for ray casting.
    pub fn new(network: &PipeNetwork) -> Self {
        let radius = network.radius() as f64;
        let n = network.segments().len();
        let segments = network
            .segments()
            .iter()
            .enumerate()
            .map(|(i, seg)| {
                let world_to_local = rotation_matrix(seg.pose.rotation).transpose();
                let origin = seg.pose.translation.as_dvec3();
                match seg.shape {
                    SegmentShape::Straight { length } => {
                        let x_min = if i == 0 { f64::NEG_INFINITY } else { -SEAM_EPS };
                        let x_max = if i + 1 == n {
                            f64::INFINITY
                        } else {
                            length as f64 + SEAM_EPS
                        };
                        SceneSegment {
                            surface: Surface::Tube { x_min, x_max },
                            world_to_local,
                            origin,
                            sphere_centre: DVec3::ZERO,
                            sphere_radius: 0.0,
                        }
                    }
                    SegmentShape::Bend { radius: bend } => {
                        let bend = bend as f64;
                        SceneSegment {
                            surface: Surface::Torus { bend_radius: bend },
                            world_to_local,
                            origin,
                            // Chord midpoint: every centerline point is within bend/√2.
                            sphere_centre: DVec3::new(0.5 * bend, 0.0, 0.5 * bend),
                            sphere_radius: bend * std::f64::consts::FRAC_1_SQRT_2 + radius,
                        }
                    }
                }
            })
            .collect();
        Self { radius, segments }
    }

    /// Inner radius of the pipe (m).
    pub fn radius(&self) -> Real {
        self.radius as Real
    }

    /// Number of segments in the scene.
    pub fn len(&self) -> usize {
        self.segments.len()
    }

    /// Whether the scene has no segments (every ray misses).
    pub fn is_empty(&self) -> bool {
        self.segments.is_empty()
    }

    /// Distance from `origin` along the unit direction `dir` (both world) to the first wall
    /// hit within `max_dist`, or `None` (also for non-finite inputs).
    pub fn cast_ray(&self, origin: Vector, dir: Vector, max_dist: Real) -> Option<Real> {
        let len = dir.length();
        if !(len.is_finite() && len > 0.0) {
            return None;
        }
        let pose = Pose::from_parts(origin, Rotation::IDENTITY);
        let view = self.view(&pose, max_dist as f64)?;
        view.cast((dir / len).as_dvec3(), max_dist as f64)
            .map(|t| t as Real)
    }

    /// The segments within `range` of the camera, with the camera expressed in their frames.
    fn view(&self, camera_pose: &Pose, range: f64) -> Option<View> {
        let t = camera_pose.translation;
        let q = camera_pose.rotation;
        let finite = t.is_finite() && q.is_finite() && q.length_squared() > 1e-12;
        if !finite || !range.is_finite() {
            return None;
        }
        let cam_pos = t.as_dvec3();
        let cam_rot = rotation_matrix(q.normalize());
        let mut tubes = Vec::with_capacity(self.segments.len());
        let mut tori = Vec::with_capacity(self.segments.len());
        for seg in &self.segments {
            let o = seg.world_to_local * (cam_pos - seg.origin);
            let rot = seg.world_to_local * cam_rot;
            match seg.surface {
                Surface::Tube { x_min, x_max } => {
                    // Capsule around the clipped axis.
                    let ax = o.x.clamp(x_min, x_max);
                    let d2 = (o.x - ax).powi(2) + o.y * o.y + o.z * o.z;
                    if d2 <= (range + self.radius).powi(2) {
                        tubes.push(ViewSegment {
                            o,
                            rot,
                            a: x_min,
                            b: x_max,
                        });
                    }
                }
                Surface::Torus { bend_radius } => {
                    let dist = (o - seg.sphere_centre).length() - seg.sphere_radius;
                    if dist <= range {
                        tori.push((
                            dist,
                            ViewSegment {
                                // Torus maths is centred on the centre of curvature.
                                o: o - DVec3::new(0.0, 0.0, bend_radius),
                                rot,
                                a: bend_radius,
                                b: seg.sphere_radius,
                            },
                        ));
                    }
                }
            }
        }
        tori.sort_by(|a, b| a.0.total_cmp(&b.0));
        Some(View {
            radius: self.radius,
            tubes,
            tori: tori.into_iter().map(|(_, v)| v).collect(),
        })
    }
}

/// The camera in one segment's frame.
#[derive(Clone, Copy, Debug)]
struct ViewSegment {
    /// Camera position in the local frame (for tori: relative to the centre of curvature).
    o: DVec3,
    /// Camera-to-local rotation.
    rot: DMat3,
    /// Tubes: x_min; tori: bend radius.
    a: f64,
    /// Tubes: x_max; tori: bounding sphere radius.
    b: f64,
}

/// The scene as seen from one camera pose.
struct View {
    radius: f64,
    tubes: Vec<ViewSegment>,
    tori: Vec<ViewSegment>,
}

impl View {
    /// First hit along the camera-frame unit direction `dir` within `max`.
    fn cast(&self, dir: DVec3, max: f64) -> Option<f64> {
        let mut best = max;
        let mut hit = false;
        let r = self.radius;
        for s in &self.tubes {
            let d = s.rot * dir;
            if let Some(t) = ray_tube(s.o, d, r, s.a, s.b, best) {
                best = t;
                hit = true;
            }
        }
        for s in &self.tori {
            let d = s.rot * dir;
            // Ray vs bounding sphere (centre at (b/2, 0, -b/2) relative to the curvature centre).
            let bend = s.a;
            let oc = s.o - DVec3::new(0.5 * bend, 0.0, -0.5 * bend);
            let half_b = oc.dot(d);
            let c = oc.dot(oc) - s.b * s.b;
            let disc = half_b * half_b - c;
            if disc.is_nan() || disc < 0.0 {
                continue;
            }
            let sq = disc.sqrt();
            let lo = (-half_b - sq).max(0.0);
            let hi = (-half_b + sq).min(best);
            if lo >= hi {
                continue;
            }
            if let Some(t) = ray_torus(s.o, d, bend, r, lo, hi) {
                best = t;
                hit = true;
            }
        }
        hit.then_some(best)
    }
}

/// First hit `t` in `[0, t_max)` of the ray `o + t·d` with the cylinder `y² + z² = r²`
/// clipped to `x_min ≤ x ≤ x_max`.
fn ray_tube(o: DVec3, d: DVec3, r: f64, x_min: f64, x_max: f64, t_max: f64) -> Option<f64> {
    let a = d.y * d.y + d.z * d.z;
    if a.is_nan() || a < 1e-20 {
        return None;
    }
    let half_b = o.y * d.y + o.z * d.z;
    let c = o.y * o.y + o.z * o.z - r * r;
    let disc = half_b * half_b - a * c;
    if disc.is_nan() || disc < 0.0 {
        return None;
    }
    // Numerically stable roots.
    let q = -(half_b + half_b.signum() * disc.sqrt());
    let (mut t0, mut t1) = (q / a, if q != 0.0 { c / q } else { q / a });
    if t0 > t1 {
        std::mem::swap(&mut t0, &mut t1);
    }
    [t0, t1].into_iter().find(|&t| {
        let x = o.x + t * d.x;
        t >= 0.0 && t < t_max && x >= x_min && x <= x_max
    })
}

/// First hit `t` in `[lo, hi]` of the ray `o + t·d` (|d| = 1, `o` relative to the centre of
/// curvature) with the torus of centerline radius `bend` and tube radius `r` revolving about
/// y, clipped to the bend's wedge (x ≥ 0, z ≤ 0 in these coordinates).
fn ray_torus(o: DVec3, d: DVec3, bend: f64, r: f64, lo: f64, hi: f64) -> Option<f64> {
    // Shift the origin to the interval start for better conditioning.
    let o = o + d * lo;
    let len = hi - lo;
    let m = o.dot(d);
    let k = o.dot(o) + bend * bend - r * r;
    let four_b2 = 4.0 * bend * bend;
    // f(t) = (|p|² + bend² − r²)² − 4 bend² (px² + pz²), monic since |d| = 1.
    let c3 = 4.0 * m;
    let c2 = 4.0 * m * m + 2.0 * k - four_b2 * (d.x * d.x + d.z * d.z);
    let c1 = 4.0 * m * k - 2.0 * four_b2 * (o.x * d.x + o.z * d.z);
    let c0 = k * k - four_b2 * (o.x * o.x + o.z * o.z);
    let f = |t: f64| (((t + c3) * t + c2) * t + c1) * t + c0;
    let df = |t: f64| ((4.0 * t + 3.0 * c3) * t + 2.0 * c2) * t + c1;
    let ddf = |t: f64| (12.0 * t + 6.0 * c3) * t + 2.0 * c2;

    // Critical points of f': roots of f'' = 12t² + 6c3 t + 2c2, sorted.
    let mut knots2 = [0.0, len, len, len];
    let mut n2 = 1;
    let disc = 36.0 * c3 * c3 - 96.0 * c2;
    if disc > 0.0 {
        let sq = disc.sqrt();
        for t in [(-6.0 * c3 - sq) / 24.0, (-6.0 * c3 + sq) / 24.0] {
            if t > 0.0 && t < len {
                knots2[n2] = t;
                n2 += 1;
            }
        }
    }
    knots2[n2] = len;
    n2 += 1;

    // Walk the monotone pieces of f in order (their ends are the roots of f' on the
    // monotone pieces of f'), found lazily: stop at the first root inside the wedge.
    let in_wedge = |t: f64| {
        let p = o + d * t;
        p.x >= -SEAM_EPS && p.z <= SEAM_EPS
    };
    let mut start = 0.0;
    for w in knots2[..n2].windows(2) {
        if let Some(c) = bracketed_root(&df, &ddf, w[0], w[1]) {
            if c > start && c < len {
                if let Some(t) = bracketed_root(&f, &df, start, c) {
                    if in_wedge(t) {
                        return Some(lo + t);
                    }
                }
                start = c;
            }
        }
    }
    bracketed_root(&f, &df, start, len)
        .filter(|&t| in_wedge(t))
        .map(|t| lo + t)
}

/// The root of `f` in `[a, b]` if `f` changes sign there (assumed monotone), by Newton
/// iteration safeguarded with bisection.
fn bracketed_root(
    f: &impl Fn(f64) -> f64,
    df: &impl Fn(f64) -> f64,
    a: f64,
    b: f64,
) -> Option<f64> {
    let (mut a, mut b) = (a, b);
    let fa = f(a);
    if fa == 0.0 {
        return Some(a);
    }
    let fb = f(b);
    let product = fa * fb;
    if product.is_nan() || product >= 0.0 {
        return None;
    }
    let neg_at_a = fa < 0.0;
    let mut t = 0.5 * (a + b);
    for _ in 0..64 {
        let ft = f(t);
        if ft == 0.0 {
            return Some(t);
        }
        if (ft < 0.0) == neg_at_a {
            a = t;
        } else {
            b = t;
        }
        let newton = t - ft / df(t);
        let next = if newton > a && newton < b {
            newton
        } else {
            0.5 * (a + b)
        };
        if (next - t).abs() < 1e-11 || b - a < 1e-11 {
            return Some(next);
        }
        t = next;
    }
    Some(t)
}

/// The rotation matrix of `q` in f64, normalised in f64 so that it is orthonormal to double
/// precision.
fn rotation_matrix(q: Rotation) -> DMat3 {
    DMat3::from_quat(q.as_dquat().normalize())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pipe::SegmentSpec;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use std::f32::consts::{FRAC_PI_2, PI};

    /// Mean of the left, right, top and bottom halves of an image.
    fn depth_image_summary(img: &[f32], w: usize, h: usize) -> (f32, f32, f32, f32) {
        let (mut l, mut r, mut t, mut b) = (0.0, 0.0, 0.0, 0.0);
        for row in 0..h {
            for col in 0..w {
                let v = img[row * w + col];
                if col < w / 2 {
                    l += v;
                } else {
                    r += v;
                }
                if row < h / 2 {
                    t += v;
                } else {
                    b += v;
                }
            }
        }
        let half = (w * h / 2) as f32;
        (l / half, r / half, t / half, b / half)
    }

    fn straight(length: Real) -> PipeNetwork {
        PipeNetwork::new(0.1, vec![SegmentSpec::Straight { length }])
    }

    fn bend_net(radius_d: Real, direction_deg: Real) -> PipeNetwork {
        PipeNetwork::new(
            0.1,
            vec![
                SegmentSpec::Straight { length: 1.0 },
                SegmentSpec::Bend {
                    radius_d,
                    direction_deg,
                },
                SegmentSpec::Straight { length: 1.0 },
            ],
        )
    }

    fn camera() -> DepthCamera {
        DepthCamera::new(DepthCameraConfig::default()).unwrap()
    }

    #[test]
    fn straight_pipe_axis_view_is_far_in_the_centre_near_at_the_border_and_symmetric() {
        let cam = camera();
        let scene = DepthScene::new(&straight(5.0));
        let pose = Pose::from_translation(Vector::new(1.0, 0.0, 0.0));
        let img = cam.render_vec(&scene, &pose);
        let (w, h) = (32, 32);
        for (row, col) in [(15, 15), (15, 16), (16, 15), (16, 16)] {
            assert_eq!(img[row * w + col], 1.0, "centre pixel ({row}, {col})");
        }
        for i in 0..w {
            for (row, col) in [(0, i), (h - 1, i), (i, 0), (i, w - 1)] {
                let v = img[row * w + col];
                assert!(v < 0.3, "border pixel ({row}, {col}) reads {v}");
            }
        }
        for row in 0..h {
            for col in 0..w {
                let v = img[row * w + col];
                assert!(
                    (v - img[row * w + (w - 1 - col)]).abs() < 1e-5,
                    "left-right at {row},{col}"
                );
                assert!(
                    (v - img[(h - 1 - row) * w + col]).abs() < 1e-5,
                    "top-bottom at {row},{col}"
                );
            }
        }
    }

    #[test]
    fn perpendicular_ray_from_the_axis_hits_at_the_radius() {
        let cfg = DepthCameraConfig {
            width: 1,
            height: 1,
            range_m: 0.5,
            ..DepthCameraConfig::default()
        };
        let cam = DepthCamera::new(cfg).unwrap();
        for net in [straight(2.0), bend_net(1.0, 90.0)] {
            let scene = DepthScene::new(&net);
            for k in 0..12 {
                // Camera x pointing radially at roll angle k·30°.
                let roll = Rotation::from_axis_angle(Vector::X, k as Real * PI / 6.0);
                let look = roll * Rotation::from_axis_angle(Vector::Z, FRAC_PI_2);
                let pose = Pose::from_parts(Vector::new(0.5, 0.0, 0.0), look);
                let mut out = [0.0];
                cam.render(&scene, &pose, &mut out);
                let want = 0.05 / 0.5;
                assert!(
                    (out[0] - want).abs() < 1e-4,
                    "roll {k}: {} vs {want}",
                    out[0]
                );
                let dir = look * Vector::X;
                let t = scene
                    .cast_ray(Vector::new(0.5, 0.0, 0.0), dir, 1.0)
                    .unwrap();
                assert!((t - 0.05).abs() < 1e-5, "cast_ray {t}");
            }
        }
        // Below the minimum range the reading saturates at near / range.
        let cam = DepthCamera::new(DepthCameraConfig { near_m: 0.1, ..cfg }).unwrap();
        let pose = Pose::from_parts(
            Vector::new(0.5, 0.0, 0.0),
            Rotation::from_axis_angle(Vector::Z, FRAC_PI_2),
        );
        let mut out = [0.0];
        cam.render(&DepthScene::new(&straight(2.0)), &pose, &mut out);
        assert!((out[0] - 0.2).abs() < 1e-6, "{}", out[0]);
    }

    /// Camera on the axis 0.15 m before a 1D bend, looking along the pipe: the half means of
    /// the whole image and of its central 12×12 window (the part that sees past the straight).
    fn before_bend(direction_deg: Real) -> ([f32; 4], [f32; 4], f32) {
        let cam = camera();
        let net = bend_net(1.0, direction_deg);
        let pose = Pose::from_translation(Vector::new(0.85, 0.0, 0.0));
        let img = cam.render_vec(&DepthScene::new(&net), &pose);
        let whole = depth_image_summary(&img, 32, 32);
        let window: Vec<f32> = (10..22)
            .flat_map(|row| (10..22).map(move |col| (row, col)))
            .map(|(row, col)| img[row * 32 + col])
            .collect();
        let centre = depth_image_summary(&window, 12, 12);
        let max_centre = window.iter().copied().fold(0.0, f32::max);
        let arr = |(l, r, t, b): (f32, f32, f32, f32)| [l, r, t, b];
        (arr(whole), arr(centre), max_centre)
    }

    #[test]
    fn a_bend_ahead_makes_its_side_of_the_image_deeper() {
        // Reference: down a straight pipe the view is symmetric and the centre sees far.
        let img = camera().render_vec(
            &DepthScene::new(&straight(3.0)),
            &Pose::from_translation(Vector::new(0.85, 0.0, 0.0)),
        );
        let (l0, r0, t0, b0) = depth_image_summary(&img, 32, 32);
        assert!((l0 - r0).abs() < 1e-5 && (t0 - b0).abs() < 1e-5);

        // [left, right, top, bottom]
        const L: usize = 0;
        const R: usize = 1;
        const T: usize = 2;
        const B: usize = 3;
        for (dir, deep, shallow, sym) in [
            (90.0, L, R, (T, B)),
            (0.0, T, B, (L, R)),
            (270.0, R, L, (T, B)),
            (180.0, B, T, (L, R)),
        ] {
            let (whole, centre, max_centre) = before_bend(dir);
            eprintln!("bend {dir}: whole {whole:.3?} centre {centre:.3?} max {max_centre:.3}");
            // The outer wall of the 1D bend closes the view about 0.25–0.3 m ahead.
            assert!(
                max_centre < 0.4,
                "bend {dir}: centre still sees {max_centre}"
            );
            assert!(
                centre[deep] > centre[shallow] + 0.02,
                "bend {dir}: central window {centre:?}"
            );
            assert!(
                whole[deep] > whole[shallow] + 0.002,
                "bend {dir}: whole image {whole:?}"
            );
            assert!(
                (whole[sym.0] - whole[sym.1]).abs() < 1e-4,
                "bend {dir}: the image stays symmetric across the bend plane {whole:?}"
            );
        }
    }

    /// Brute-force reference: march along the ray until the point leaves the pipe.
    fn march(net: &PipeNetwork, o: Vector, d: Vector, max: Real) -> Option<Real> {
        let step = 1e-4;
        let r = net.radius();
        let mut t = 0.0;
        while t <= max {
            if net.project(o + d * t).lateral >= r {
                return Some(t);
            }
            t += step;
        }
        None
    }

    #[test]
    fn ray_torus_matches_brute_force_marching() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut torus_hits = 0;
        let mut total = 0;
        for (radius_d, dir) in [(1.0, 90.0), (2.0, 0.0), (1.0, 215.0), (3.0, 300.0)] {
            let net = bend_net(radius_d, dir);
            let scene = DepthScene::new(&net);
            let bend = &net.segments()[1];
            for _ in 0..80 {
                // A random point inside the bend's tube and a random direction.
                let s = rng.random_range(0.0..bend.length());
                let f = bend.frame_at(s);
                let phi = rng.random_range(0.0..2.0 * PI);
                let rho = 0.05 * rng.random_range(0.0..0.9f32).sqrt();
                let off = f.rotation * Vector::new(0.0, rho * phi.cos(), rho * phi.sin());
                let o = f.origin + off;
                let d = loop {
                    let v = Vector::new(
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-1.0..1.0),
                    );
                    let l = v.length();
                    if l > 0.1 && l <= 1.0 {
                        break v / l;
                    }
                };
                let max = 0.5;
                let got = scene.cast_ray(o, d, max);
                let want = march(&net, o, d, max);
                match (got, want) {
                    (Some(g), Some(w)) => {
                        assert!((g - w).abs() < 1e-3, "ray {o:?} {d:?}: {g} vs {w}");
                        let raw = bend.project(o + d * g).raw;
                        if (0.0..=FRAC_PI_2).contains(&raw) {
                            torus_hits += 1;
                        }
                    }
                    (None, None) => {}
                    (g, w) => {
                        // Only a hit right at the range limit may differ.
                        let edge = g.or(w).unwrap();
                        assert!(edge > max - 1e-3, "ray {o:?} {d:?}: {g:?} vs {w:?}");
                    }
                }
                total += 1;
            }
        }
        assert!(
            torus_hits > total / 2,
            "only {torus_hits} of {total} rays hit the bend"
        );
    }

    #[test]
    fn outside_or_non_finite_poses_give_values_in_range() {
        let cam = camera();
        let net = bend_net(1.0, 90.0);
        let scene = DepthScene::new(&net);
        let check = |pose: Pose| {
            let img = cam.render_vec(&scene, &pose);
            assert!(
                img.iter().all(|v| (0.0..=1.0).contains(v)),
                "{pose:?}: {img:?}"
            );
            img
        };
        let nan = check(Pose::from_translation(Vector::new(Real::NAN, 0.0, 0.0)));
        assert!(nan.iter().all(|&v| v == 1.0));
        let mut bad_rot = Pose::IDENTITY;
        bad_rot.rotation = Rotation::from_xyzw(Real::NAN, 0.0, 0.0, 1.0);
        check(bad_rot);
        bad_rot.rotation = Rotation::from_xyzw(0.0, 0.0, 0.0, 0.0);
        check(bad_rot);
        check(Pose::from_translation(Vector::new(
            Real::INFINITY,
            1.0,
            0.0,
        )));
        // Slightly outside the wall, looking in several directions, in straights and bends.
        for k in 0..16 {
            let a = k as Real * PI / 8.0;
            let rot = Rotation::from_axis_angle(Vector::new(a.cos(), a.sin(), 0.3).normalize(), a);
            check(Pose::from_parts(Vector::new(0.5, 0.0, 0.051), rot));
            check(Pose::from_parts(Vector::new(1.05, 0.06, 0.01), rot));
            check(Pose::from_parts(Vector::new(1.0, 0.05, 0.0), rot));
            check(Pose::from_parts(Vector::new(-3.0, 2.0, 1.0), rot));
        }
        // Far away: nothing within range.
        let far = check(Pose::from_translation(Vector::new(0.0, 10.0, 0.0)));
        assert!(far.iter().all(|&v| v == 1.0));
        // Rays cast with degenerate inputs.
        assert_eq!(scene.cast_ray(Vector::ZERO, Vector::ZERO, 1.0), None);
        assert_eq!(scene.cast_ray(Vector::ZERO, Vector::Y, Real::NAN), None);
    }

    #[test]
    fn open_ends_extend_the_first_and_last_straight() {
        let net = bend_net(2.0, 0.0);
        let scene = DepthScene::new(&net);
        // Looking backwards out of the entry: the wall continues, so off-axis rays still hit.
        let back = Vector::new(-0.3, 0.0, -0.2).normalize();
        let t = scene
            .cast_ray(Vector::new(0.2, 0.0, 0.0), back, 1.0)
            .unwrap();
        assert!((t - 0.05 / 0.2 * 0.3f32.hypot(0.2)).abs() < 1e-4, "{t}");
        // Beyond the end point likewise.
        let end = net.end_point();
        let fwd = Vector::new(0.2, 0.0, 0.3).normalize();
        let t = scene.cast_ray(end - Vector::Z * 0.1, fwd, 1.0).unwrap();
        assert!((t - 0.05 / 0.2 * 0.3f32.hypot(0.2)).abs() < 1e-4, "{t}");
    }

    #[test]
    fn camera_rays_follow_the_documented_frame() {
        let cam = DepthCamera::new(DepthCameraConfig {
            width: 4,
            height: 2,
            ..DepthCameraConfig::default()
        })
        .unwrap();
        let top_left = cam.ray_direction(0, 0);
        let bottom_right = cam.ray_direction(1, 3);
        assert!(
            top_left.x > 0.0 && top_left.y > 0.0 && top_left.z > 0.0,
            "{top_left:?}"
        );
        assert!(
            bottom_right.y < 0.0 && bottom_right.z < 0.0,
            "{bottom_right:?}"
        );
        // Horizontal FOV: the outer pixel centres sit 3/4 of the half-width out.
        let tan = top_left.y / top_left.x;
        assert!((tan - 0.75).abs() < 1e-5, "{tan}");
        let vfov = cam.config().vertical_fov_deg();
        assert!(
            (vfov - 2.0 * (0.5f32).atan().to_degrees()).abs() < 1e-3,
            "{vfov}"
        );
    }

    #[test]
    fn config_validation_names_the_problem() {
        assert!(DepthCameraConfig::default().validate().is_ok());
        let base = DepthCameraConfig::default();
        let cases = [
            (DepthCameraConfig { width: 0, ..base }, "width"),
            (
                DepthCameraConfig {
                    height: 5000,
                    ..base
                },
                "height",
            ),
            (
                DepthCameraConfig {
                    fov_deg: 180.0,
                    ..base
                },
                "fov_deg",
            ),
            (
                DepthCameraConfig {
                    fov_deg: Real::NAN,
                    ..base
                },
                "fov_deg",
            ),
            (
                DepthCameraConfig {
                    fov_deg: 179.0,
                    height: 64,
                    ..base
                },
                "vertical",
            ),
            (
                DepthCameraConfig {
                    range_m: 0.0,
                    ..base
                },
                "range_m",
            ),
            (
                DepthCameraConfig {
                    near_m: -0.1,
                    ..base
                },
                "near_m",
            ),
            (
                DepthCameraConfig {
                    near_m: 1.0,
                    ..base
                },
                "near_m",
            ),
        ];
        for (cfg, word) in cases {
            let err = cfg.validate().unwrap_err().to_string();
            assert!(err.contains(word), "{cfg:?}: {err}");
            assert!(DepthCamera::new(cfg).is_err());
        }
        let parsed: DepthCameraConfig = toml::from_str("width = 64\nrange_m = 2.0").unwrap();
        assert_eq!(parsed.width, 64);
        assert_eq!(parsed.height, 32);
        assert!(toml::from_str::<DepthCameraConfig>("widht = 3").is_err());
    }

    /// An `eval`-like network: 11 segments, sharp and smooth bends in all directions.
    fn eval_like() -> PipeNetwork {
        let bend = |radius_d, direction_deg| SegmentSpec::Bend {
            radius_d,
            direction_deg,
        };
        let st = |length| SegmentSpec::Straight { length };
        PipeNetwork::new(
            0.1,
            vec![
                st(1.0),
                bend(1.0, 90.0),
                st(0.5),
                bend(2.0, 0.0),
                st(0.6),
                bend(1.0, 180.0),
                st(0.4),
                bend(2.0, 270.0),
                st(0.5),
                bend(1.0, 45.0),
                st(1.0),
            ],
        )
    }

    /// Camera poses along the network: off-axis and slightly turned, looking ahead.
    fn poses_along(net: &PipeNetwork, n: usize) -> Vec<Pose> {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        (0..n)
            .map(|i| {
                let f = net.frame_at(net.length() * i as Real / n as Real);
                let off = f.rotation
                    * Vector::new(
                        0.0,
                        rng.random_range(-0.02..0.02),
                        rng.random_range(-0.02..0.02),
                    );
                let turn = Rotation::from_euler(
                    rapier3d::glamx::EulerRot::ZYX,
                    rng.random_range(-0.3..0.3),
                    rng.random_range(-0.3..0.3),
                    rng.random_range(-PI..PI),
                );
                Pose::from_parts(f.origin + off, (f.rotation * turn).normalize())
            })
            .collect()
    }

    #[test]
    fn renders_along_a_network_stay_in_range_and_match_single_rays() {
        let net = eval_like();
        let scene = DepthScene::new(&net);
        let cam = camera();
        let range = cam.config().range_m;
        for pose in poses_along(&net, 40) {
            let img = cam.render_vec(&scene, &pose);
            assert!(img.iter().all(|v| (0.0..=1.0).contains(v)));
            // Inside the pipe every view hits a wall somewhere within 1 m.
            assert!(img.iter().any(|&v| v < 1.0));
            for (row, col) in [(0, 0), (16, 16), (31, 5), (7, 29)] {
                let dir = pose.rotation * cam.ray_direction(row, col);
                let t = scene.cast_ray(pose.translation, dir, range);
                let want = t.map_or(1.0, |t| t / range);
                assert!((img[row * 32 + col] - want).abs() < 1e-5);
            }
        }
    }
}
