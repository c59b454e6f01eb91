//! Rerun output of a session: every session is recorded (in memory, written to its `.rrd`
//! file at each episode end and served whole, footer included, on download) and, when the
//! server has a rerun address, streamed live to a rerun viewer. The pipe is logged once; each
//! published frame logs the link and wheel poses, the depth image and the progress and reward
//! scalars on the `sim_time` and `step` timelines; skill switches and episode ends are text.

use crate::protocol::{Frame, Scene};
use rerun::archetypes::{Boxes3D, DepthImage, LineStrips3D, Points3D, Scalars, TextLog};
use rerun::datatypes::Quaternion;
use rerun::sink::MemorySinkStorage;
use rerun::{RecordingStream, RecordingStreamBuilder, TimeCell};
use std::path::{Path, PathBuf};

/// Application id the recordings carry.
const APP_ID: &str = "pirate-hrl";

/// Points per ring drawn on the pipe wall.
const RING_POINTS: usize = 24;
/// A ring every this many centerline points (1 cm apart): every 10 cm.
const RING_EVERY: usize = 10;

/// The rerun streams of one session: its recording and, optionally, a live viewer.
#[derive(Clone)]
pub struct Recorder {
    streams: Vec<RecordingStream>,
    memory: MemorySinkStorage,
    path: PathBuf,
}

impl Recorder {
    /// Starts recording session `id` to `path` (and streaming to `live`, a rerun gRPC url such
    /// as `rerun+http://127.0.0.1:9876/proxy`), logging the pipe of `scene`.
    pub fn start(id: &str, path: &Path, live: Option<&str>, scene: &Scene) -> Result<Self, String> {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir)
                .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
        }
        let (recording, memory) = RecordingStreamBuilder::new(APP_ID)
            .recording_id(id)
            .memory()
            .map_err(|e| format!("cannot record session {id}: {e}"))?;
        let mut streams = vec![recording];
        if let Some(url) = live {
            let stream = RecordingStreamBuilder::new(APP_ID)
                .recording_id(id)
                .connect_grpc_opts(url)
                .map_err(|e| format!("cannot stream to the rerun viewer at {url}: {e}"))?;
            streams.push(stream);
        }
        let r = Self {
            streams,
            memory,
            path: path.to_path_buf(),
        };
        r.scene(scene);
        Ok(r)
    }

    /// The `.rrd` file the recording is written to.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The whole recording so far as `.rrd` bytes (a complete file, footer included).
    pub fn bytes(&self) -> Result<Vec<u8>, String> {
        MemorySinkStorage::concat_memory_sinks_as_bytes(&[&self.memory])
            .map_err(|e| format!("cannot encode the recording: {e}"))
    }

    /// Writes the recording so far to its file.
    pub fn save(&self) -> Result<(), String> {
        let bytes = self.bytes()?;
        std::fs::write(&self.path, bytes)
            .map_err(|e| format!("cannot write {}: {e}", self.path.display()))
    }

    fn each(&self, f: impl Fn(&RecordingStream) -> rerun::RecordingStreamResult<()>) {
        for s in &self.streams {
            if let Err(e) = f(s) {
                tracing::warn!("rerun logging failed: {e}");
            }
        }
    }

    /// Logs the pipe: its centerline and rings on the wall.
    pub fn scene(&self, scene: &Scene) {
        let centerline: Vec<[f32; 3]> = scene.centerline.clone();
        let rings = rings(&scene.centerline, scene.radius_m);
        self.each(|s| {
            s.log_static("pipe/centerline", &LineStrips3D::new([centerline.clone()]))?;
            s.log_static("pipe/wall", &LineStrips3D::new(rings.clone()))
        });
    }

    /// Logs one frame.
    pub fn frame(&self, f: &Frame) {
        let centers: Vec<[f32; 3]> = f.links.iter().map(|p| p.p).collect();
        let quats: Vec<Quaternion> = f.links.iter().map(|p| Quaternion::from_xyzw(p.q)).collect();
        let wheels: Vec<[f32; 3]> = f.wheels.iter().map(|p| p.p).collect();
        let depth = f.depth.as_ref().map(|d| {
            let bytes: Vec<u8> = d.mm.iter().flat_map(|v| v.to_le_bytes()).collect();
            DepthImage::from_gray16(bytes, [d.width, d.height]).with_meter(1000.0)
        });
        self.each(|s| {
            s.set_time(
                "sim_time",
                std::time::Duration::from_secs_f32(f.sim_time_s.max(0.0)),
            );
            s.set_time("step", TimeCell::from_sequence(f.steps as i64));
            s.log(
                "robot/links",
                &Boxes3D::from_centers_and_half_sizes(
                    centers.clone(),
                    centers.iter().map(|_| [0.04, 0.016, 0.016]),
                )
                .with_quaternions(quats.clone()),
            )?;
            s.log(
                "robot/wheels",
                &Points3D::new(wheels.clone()).with_radii([0.014]),
            )?;
            if let Some(d) = &depth {
                s.log("camera/depth", d)?;
            }
            s.log(
                "telemetry/progress_m",
                &Scalars::single(f.progress_m as f64),
            )?;
            s.log("telemetry/reward", &Scalars::single(f.reward as f64))
        });
    }

    /// Logs a text event (skill switch, episode end).
    pub fn event(&self, text: &str) {
        self.each(|s| s.log("events", &TextLog::new(text.to_string())));
    }

    /// Sends everything logged so far on to the sinks.
    pub fn flush(&self) {
        for s in &self.streams {
            if let Err(e) = s.flush_blocking() {
                tracing::warn!("rerun flush failed: {e}");
            }
        }
    }
}

/// Circles of `radius` around the centerline every [`RING_EVERY`] points.
fn rings(centerline: &[[f32; 3]], radius: f32) -> Vec<Vec<[f32; 3]>> {
    let sub = |a: [f32; 3], b: [f32; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let cross = |a: [f32; 3], b: [f32; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let unit = |a: [f32; 3]| {
        let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt().max(1e-9);
        [a[0] / n, a[1] / n, a[2] / n]
    };
    (1..centerline.len())
        .step_by(RING_EVERY)
        .map(|i| {
            let c = centerline[i];
            let t = unit(sub(c, centerline[i - 1]));
            let helper = if t[2].abs() < 0.9 {
                [0.0, 0.0, 1.0]
            } else {
                [1.0, 0.0, 0.0]
            };
            let a = unit(cross(t, helper));
            let b = cross(t, a);
            (0..=RING_POINTS)
                .map(|k| {
                    let phi = k as f32 / RING_POINTS as f32 * std::f32::consts::TAU;
                    let (cs, sn) = (phi.cos() * radius, phi.sin() * radius);
                    [
                        c[0] + cs * a[0] + sn * b[0],
                        c[1] + cs * a[1] + sn * b[1],
                        c[2] + cs * a[2] + sn * b[2],
                    ]
                })
                .collect()
        })
        .collect()
}
