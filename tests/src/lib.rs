//! Fixtures shared by the test files in `tests/tests/`: scratch directories, the L-shaped
//! test pipe, the repository's root, finding the tools the environment-dependent tests
//! need ([`probe`]), and the source fingerprint the Python extension is built with
//! ([`fingerprint`], the extension's own `python/fingerprint.rs`).

#[path = "../../python/fingerprint.rs"]
pub mod fingerprint;
pub mod probe;

use pirate_sim::pipe::{PipeNetwork, SegmentSpec};
use pirate_sim::world::World;
use std::path::PathBuf;

pub use tempfile::TempDir;

/// A fresh scratch directory `pirate-TAG-…` under the system's temporary directory, removed
/// with everything in it when dropped.
pub fn temp_dir(tag: &str) -> TempDir {
    tempfile::Builder::new()
        .prefix(&format!("pirate-{tag}-"))
        .tempdir()
        .expect("a scratch directory under the system's temporary directory")
}

/// The repository's root directory.
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ sits in the repository")
        .to_path_buf()
}

/// Length of the L pipe's first straight (m).
pub const L_PIPE_LEAD_M: f32 = 1.0;

/// An L-shaped pipe of inner diameter `d`: [`L_PIPE_LEAD_M`] of level pipe, a 90° bend of
/// radius 2·`d` turning up (direction 0°), then `rise_m` of vertical pipe.
pub fn l_pipe(d: f32, rise_m: f32) -> PipeNetwork {
    PipeNetwork::new(
        d,
        vec![
            SegmentSpec::Straight {
                length: L_PIPE_LEAD_M,
            },
            SegmentSpec::Bend {
                radius_d: 2.0,
                direction_deg: 0.0,
            },
            SegmentSpec::Straight { length: rise_m },
        ],
    )
}

/// Arclength where the vertical part of an [`l_pipe`] of diameter `d` begins (m).
pub fn l_pipe_rise_start(d: f32) -> f32 {
    L_PIPE_LEAD_M + 2.0 * d * std::f32::consts::FRAC_PI_2
}

/// Holds `action` on `w` for `seconds` of simulated time; returns the physics steps taken.
///
/// # Panics
/// If the simulation diverges.
pub fn run(w: &mut World, action: &[f32; 12], seconds: f32) -> usize {
    w.set_action(action);
    let n = (seconds / w.config.dt).round() as usize;
    for _ in 0..n {
        w.step().expect("simulation stays sound");
    }
    n
}

/// How far along the network the robot's front module is (m).
pub fn progress(w: &World) -> f32 {
    w.network
        .project(w.pose(w.robot.handles.modules[0]).translation)
        .s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_l_pipe_turns_up_where_its_rise_starts() {
        let net = l_pipe(0.1, 2.0);
        let s = l_pipe_rise_start(0.1);
        assert!((net.length() - (s + 2.0)).abs() < 1e-4, "{}", net.length());
        let up = net.frame_at(s + 0.5).tangent();
        assert!(up.z > 0.999, "{up:?}");
        let level = net.frame_at(0.5).tangent();
        assert!(level.z.abs() < 1e-4, "{level:?}");
    }

    #[test]
    fn scratch_directories_are_fresh_and_removed_when_dropped() {
        let (a, b) = (temp_dir("fixture"), temp_dir("fixture"));
        assert_ne!(a.path(), b.path());
        std::fs::write(a.path().join("file"), "x").unwrap();
        let path = a.path().to_path_buf();
        drop(a);
        assert!(!path.exists());
        assert!(b.path().is_dir());
    }
}
