//! Starting a Gaussian policy at "hold still": its mean action at initialisation is the one
//! that keeps the posture of the states it starts from (position-mode joints at their
//! current angles, velocity-mode actuators at rest), instead of 0, which in position mode
//! means mid-range and would straighten the joints and open both Vs.

use candle_core::{Device, Tensor};

use pirate_sim::env::layout::KINEMATIC;
use pirate_sim::robot::actuators::{limits, position_action};
use pirate_sim::robot::layout::NUM_WHEELS;
use pirate_sim::robot::{ControlMode, RobotParams, NUM_ACTUATORS};

use super::error::Fallible;
use super::learner::Learner;

/// Name of the policy mean's output bias among the network's variables.
const MEAN_BIAS: &str = "pi_out.bias";

/// Index of the first joint among the actuators (the wheels come first in action order).
const FIRST_JOINT: usize = NUM_WHEELS;

/// The mean over `observations` (raw, kinematic block first) of the action that holds each
/// one's posture under `modes`.
pub fn hold_action(
    modes: &[ControlMode; NUM_ACTUATORS],
    observations: &[Vec<f32>],
    params: &RobotParams,
) -> Vec<f32> {
    let joints_at = KINEMATIC
        .iter()
        .take_while(|b| b.name != "joint_position")
        .map(|b| b.len)
        .sum::<usize>();
    let n = observations.len().max(1) as f32;
    (0..NUM_ACTUATORS)
        .map(|i| {
            if i < FIRST_JOINT || modes[i] != ControlMode::Position {
                return 0.0;
            }
            let lim = limits(params, i);
            observations
                .iter()
                .filter_map(|o| o.get(joints_at + i - FIRST_JOINT))
                .map(|q| position_action(&lim, *q))
                .sum::<f32>()
                / n
        })
        .collect()
}

/// Sets the policy mean's output bias of `learner` to `action` (a continuous head only).
pub fn start_at(learner: &mut Learner, action: &[f32]) -> Fallible<()> {
    if let Some(bias) = learner.net.params.vars().get(MEAN_BIAS) {
        if bias.as_tensor().dims() == [action.len()] {
            bias.set(&Tensor::from_slice(action, action.len(), &Device::Cpu)?)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use pirate_sim::env::KINEMATIC_LEN;
    use pirate_sim::robot::actuators::position_setpoint;

    #[test]
    fn the_hold_action_asks_for_the_observed_angles() {
        let params = RobotParams::default();
        let mut obs = vec![0.0; KINEMATIC_LEN];
        obs[..6].copy_from_slice(&[0.1, 0.32, 0.5, 0.32, 0.51, -0.2]);
        let modes = pirate_policies::skill::Skill::EnterTurn.modes();
        let a = hold_action(&modes, &[obs.clone(), obs], &params);
        assert!(
            a[..7].iter().all(|v| *v == 0.0),
            "wheels and J1 (velocity) rest"
        );
        for j in 1..6 {
            let q = position_setpoint(&limits(&params, FIRST_JOINT + j), a[FIRST_JOINT + j]);
            assert!(
                (q - [0.1, 0.32, 0.5, 0.32, 0.51, -0.2][j]).abs() < 1e-5,
                "J{}",
                j + 1
            );
        }
    }
}
