//! The scripted experts take real bends: single bends of both radii, a climb into vertical
//! pipe, and the paper's static training pipe.

use pirate_policies::{Context, Policy};
use pirate_sim::env::{EndReason, Env, EnvConfig, Info};
use pirate_sim::scenario;

fn run_scripted(name: &str, seed: u64) -> Info {
    let mut env = Env::new(scenario::find(name).unwrap(), EnvConfig::default()).unwrap();
    let (mut obs, _) = env.reset(seed);
    let mut agent = pirate_policies::scripted::agent();
    agent.reset(seed);
    loop {
        let cmd = agent
            .act(&Context {
                obs: &obs,
                env: &env,
            })
            .unwrap();
        env.set_control_modes(&cmd.modes);
        let step = env.step(&cmd.action);
        if step.terminated || step.truncated {
            return step.info;
        }
        obs = step.obs;
    }
}

#[test]
fn scripted_takes_single_bends_climbs_and_drives_the_static_pipe() {
    for name in ["bend-1d", "bend-2d", "vertical-up", "static-3-junction"] {
        let info = run_scripted(name, 0);
        assert_eq!(
            info.end,
            Some(EndReason::Success),
            "{name}: ended {:?} after {:.2} m",
            info.end,
            info.distance_m
        );
    }
}
