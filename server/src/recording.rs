//! Rerun output of a session: every session is recorded (in memory, written to its `.rrd`
//! file at each episode end and served whole, footer included, on download) and, when the
//! server has a rerun address, streamed live to a rerun viewer. The pipe is logged once; each
//! published frame logs the link and wheel poses, the depth image and the progress and reward
//! scalars on the `sim_time` and `step` timelines; skill switches and episode ends are text.

use crate::protocol::{Frame, Scene};
use glam::Vec3;
use rerun::archetypes::{Boxes3D, DepthImage, LineStrips3D, Points3D, Scalars, TextLog};
use rerun::datatypes::Quaternion;
use rerun::external::re_log_encoding::EncodeError;
use rerun::sink::MemorySinkStorage;
use rerun::{RecordingStream, RecordingStreamBuilder, RecordingStreamError, TimeCell};
use std::path::{Path, PathBuf};

/// Application id the recordings carry.
const APP_ID: &str = "pirate-hrl";

/// Points per ring drawn on the pipe wall.
const RING_POINTS: usize = 24;
/// A ring every this many centerline points (1 cm apart): every 10 cm.
const RING_EVERY: usize = 10;

/// Why a session could not be recorded or its recording not be written.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    /// The recordings directory could not be created.
    #[error("cannot create {}: {source}", dir.display())]
    CreateDir {
        /// The directory.
        dir: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// rerun could not open the in-memory recording.
    #[error("cannot record session {id}: {source}")]
    Record {
        /// The session id.
        id: String,
        /// rerun's reason.
        source: RecordingStreamError,
    },
    /// rerun could not connect to the live viewer.
    #[error("cannot stream to the rerun viewer at {url}: {source}")]
    Live {
        /// The viewer's url.
        url: String,
        /// rerun's reason.
        source: RecordingStreamError,
    },
    /// The recording could not be encoded as `.rrd` bytes.
    #[error("cannot encode the recording: {0}")]
    Encode(#[from] EncodeError),
    /// The `.rrd` file could not be written.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
}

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
    pub fn start(
        id: &str,
        path: &Path,
        live: Option<&str>,
        scene: &Scene,
    ) -> Result<Self, RecordingError> {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|source| RecordingError::CreateDir {
                dir: dir.to_path_buf(),
                source,
            })?;
        }
        let (recording, memory) = RecordingStreamBuilder::new(APP_ID)
            .recording_id(id)
            .memory()
            .map_err(|source| RecordingError::Record {
                id: id.to_string(),
                source,
            })?;
        let mut streams = vec![recording];
        if let Some(url) = live {
            let stream = RecordingStreamBuilder::new(APP_ID)
                .recording_id(id)
                .connect_grpc_opts(url)
                .map_err(|source| RecordingError::Live {
                    url: url.to_string(),
                    source,
                })?;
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
    pub fn bytes(&self) -> Result<Vec<u8>, RecordingError> {
        Ok(MemorySinkStorage::concat_memory_sinks_as_bytes(&[
            &self.memory
        ])?)
    }

    /// Writes the recording so far to its file.
    pub fn save(&self) -> Result<(), RecordingError> {
        let bytes = self.bytes()?;
        std::fs::write(&self.path, bytes).map_err(|source| RecordingError::Write {
            path: self.path.clone(),
            source,
        })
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
    (1..centerline.len())
        .step_by(RING_EVERY)
        .map(|i| {
            let c = Vec3::from(centerline[i]);
            let t = (c - Vec3::from(centerline[i - 1])).normalize_or(Vec3::X);
            let (a, b) = t.any_orthonormal_pair();
            (0..=RING_POINTS)
                .map(|k| {
                    let phi = k as f32 / RING_POINTS as f32 * std::f32::consts::TAU;
                    (c + a * (phi.cos() * radius) + b * (phi.sin() * radius)).to_array()
                })
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rings_circle_the_centerline_across_the_pipe() {
        // Along x, then turning up into z: a ring every RING_EVERY points.
        let centerline: Vec<[f32; 3]> = (0..=40)
            .map(|i| {
                let s = i as f32 * 0.01;
                if s <= 0.2 {
                    [s, 0.0, 0.0]
                } else {
                    [0.2, 0.0, s - 0.2]
                }
            })
            .collect();
        let rings = rings(&centerline, 0.05);
        assert_eq!(rings.len(), 4);
        for (ring, i) in rings.iter().zip((1..centerline.len()).step_by(RING_EVERY)) {
            let c = Vec3::from(centerline[i]);
            let t = (c - Vec3::from(centerline[i - 1])).normalize();
            assert_eq!(ring.len(), RING_POINTS + 1);
            let gap = Vec3::from(ring[0]) - Vec3::from(ring[RING_POINTS]);
            assert!(gap.length() < 1e-6, "the ring closes");
            for p in ring {
                let r = Vec3::from(*p) - c;
                assert!((r.length() - 0.05).abs() < 1e-6, "{r:?}");
                assert!(r.dot(t).abs() < 1e-6, "{r:?} leaves the plane across {t:?}");
            }
        }
    }
}
