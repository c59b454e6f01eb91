//! The observation's blocks with their bounds, for the Python `observation_space`: the
//! previous action lies in [−1, 1] and the depth image in [0, 1]; every other kinematic
//! value is unbounded (positions, speeds, noisy readings).

use pirate_sim::env::layout::{kinematic_blocks, Frame, DEPTH_BLOCK};
use pirate_sim::env::StateSet;

/// One block: name, length, lower and upper bound of each of its values.
pub type BoundedBlock = (&'static str, usize, f32, f32);

/// The blocks of an observation of `state_set` in `frame` with a `pixels`-value depth image,
/// in order.
pub fn blocks(state_set: StateSet, frame: Frame, pixels: usize) -> Vec<BoundedBlock> {
    let mut out: Vec<BoundedBlock> = kinematic_blocks(frame)
        .iter()
        .map(|b| match b.name {
            "previous_action" => (b.name, b.len, -1.0, 1.0),
            _ => (b.name, b.len, f32::NEG_INFINITY, f32::INFINITY),
        })
        .collect();
    if state_set == StateSet::Visual {
        out.push((DEPTH_BLOCK, pixels, 0.0, 1.0));
    }
    out
}
