//! Rerun output of a session: each episode is recorded to its own `.rrd` file, streamed to
//! disk by rerun's file sink as it runs, in chunks of [`BATCH_TICK`] of logging (rerun keeps
//! only a small manifest entry per chunk in memory until the episode ends and writes it as the
//! file's footer, which `rerun rrd verify` and random access need), and, when the server has a rerun address, the
//! whole session is streamed live to a rerun viewer. The pipe is logged at each episode's
//! start; each published frame logs the link and wheel poses, the depth image and the
//! progress and reward scalars on the `sim_time` and `step` timelines; skill switches, resets
//! and episode ends are text.

use crate::protocol::{Frame, Scene};
use glam::Vec3;
use rerun::archetypes::{Boxes3D, DepthImage, LineStrips3D, Points3D, Scalars, TextLog};
use rerun::datatypes::Quaternion;
use rerun::log::ChunkBatcherConfig;
use rerun::sink::{FileSink, FileSinkError};
use rerun::{RecordingStream, RecordingStreamBuilder, RecordingStreamError, TimeCell};
use std::path::Path;
use std::time::Duration;

/// How much logging an episode file's chunks gather (wall time): fewer, larger chunks keep the
/// footer's manifest, held in memory until the episode ends, small.
pub const BATCH_TICK: Duration = Duration::from_secs(2);

/// Application id the recordings carry.
const APP_ID: &str = "pirate-hrl";

/// Points per ring drawn on the pipe wall.
const RING_POINTS: usize = 24;
/// A ring every this many centerline points (1 cm apart): every 10 cm.
const RING_EVERY: usize = 10;

/// Why a session or an episode could not be recorded.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    /// rerun could not open a recording stream.
    #[error("cannot record {id}: {source}")]
    Record {
        /// The session or episode id.
        id: String,
        /// rerun's reason.
        source: RecordingStreamError,
    },
    /// rerun could not create the episode's `.rrd` file.
    #[error("cannot write the recording of {id}: {source}")]
    File {
        /// The episode id.
        id: String,
        /// rerun's reason.
        source: FileSinkError,
    },
    /// rerun could not connect to the live viewer.
    #[error("cannot stream to the rerun viewer at {url}: {source}")]
    Live {
        /// The viewer's url.
        url: String,
        /// rerun's reason.
        source: RecordingStreamError,
    },
}

/// The rerun streams of one session: the running episode's file and, optionally, a live
/// viewer.
pub struct Recorder {
    live: Option<RecordingStream>,
    episode: Option<RecordingStream>,
}

impl Recorder {
    /// A recorder of session `id`, streaming it to `live` (a rerun gRPC url such as
    /// `rerun+http://127.0.0.1:9876/proxy`) if given; episodes are recorded from
    /// [`Recorder::begin_episode`] on.
    pub fn new(id: &str, live: Option<&str>) -> Result<Self, RecordingError> {
        let live = live
            .map(|url| {
                RecordingStreamBuilder::new(APP_ID)
                    .recording_id(id)
                    .connect_grpc_opts(url)
                    .map_err(|source| RecordingError::Live {
                        url: url.to_string(),
                        source,
                    })
            })
            .transpose()?;
        Ok(Self {
            live,
            episode: None,
        })
    }

    /// Starts recording episode `id` to the file `path` (ending the episode recorded before,
    /// if any), logging the pipe of `scene`.
    pub fn begin_episode(
        &mut self,
        id: &str,
        path: &Path,
        scene: &Scene,
    ) -> Result<(), RecordingError> {
        self.end_episode();
        let stream = RecordingStreamBuilder::new(APP_ID)
            .recording_id(id)
            .batcher_config(ChunkBatcherConfig {
                flush_tick: BATCH_TICK,
                flush_num_bytes: 4 * 1024 * 1024,
                ..ChunkBatcherConfig::DEFAULT
            })
            .buffered()
            .map_err(|source| RecordingError::Record {
                id: id.to_string(),
                source,
            })?;
        let sink = FileSink::new(path).map_err(|source| RecordingError::File {
            id: id.to_string(),
            source,
        })?;
        stream.set_sink(Box::new(sink));
        self.episode = Some(stream);
        self.scene(scene);
        Ok(())
    }

    /// Ends the running episode's recording: everything logged is written to its file, and
    /// the file is closed.
    pub fn end_episode(&mut self) {
        if let Some(stream) = self.episode.take() {
            if let Err(e) = stream.flush_blocking() {
                tracing::warn!("rerun flush failed: {e}");
            }
            stream.disconnect();
        }
    }

    fn each(&self, f: impl Fn(&RecordingStream) -> rerun::RecordingStreamResult<()>) {
        for s in self.episode.iter().chain(self.live.iter()) {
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

    /// Logs a text event (skill switch, reset, episode end).
    pub fn event(&self, text: &str) {
        self.each(|s| s.log("events", &TextLog::new(text.to_string())));
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        self.end_episode();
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
