//! A step-by-step trace of an agent (the scripted expert unless named) on one episode, to
//! see why a seed fails.
//!
//! `cargo run --release -p pirate-tests --example expert_trace SCENARIO SEED [EVERY] [AGENT]`
//! (AGENT: a registry name, e.g. a learned skill under the scripted master) prints,
//! every EVERY control steps (default 10) and whenever the skill or phase changes: the step,
//! the skill and its phase, the nose's and tail's arclength relative to the focused bend,
//! the joint angles (degrees), which wheels press on the wall, the front roll error for the bend
//! ahead of the front and the rear roll error for the rules' focused bend (degrees). Run
//! it on development seeds (0–99) only.

use pirate_policies::handoff;
use pirate_policies::policy::Context;
use pirate_policies::registry::Registry;
use pirate_policies::scripted::sensing;
use pirate_sim::env::{Env, EnvConfig};
use pirate_sim::scenario::{bundled, Scenario};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [name, seed, rest @ ..] = args.as_slice() else {
        eprintln!("usage: expert_trace SCENARIO SEED [EVERY] [AGENT]");
        std::process::exit(2);
    };
    let seed: u64 = seed.parse().expect("SEED is an integer");
    let every: u32 = rest
        .first()
        .map_or(10, |e| e.parse().expect("EVERY is an integer"));
    let scenario = bundled()
        .into_iter()
        .find(|s| &s.name == name)
        .unwrap_or_else(|| Scenario::load(name).expect("a bundled name or a scenario file"));
    let agent = rest.get(1).map_or("scripted", String::as_str);
    let registry = Registry::bundled();
    let config = registry
        .info(agent)
        .expect("a registered agent")
        .env_config(EnvConfig::default());
    let mut env = Env::new(scenario, config).expect("the scenario builds");
    let (mut obs, mut info) = env.reset(seed);
    let mut policy = registry.agent(agent).expect("the agent loads");
    policy.reset(seed);
    {
        let w = env.world().expect("reset");
        println!("diameter {:.0} mm", w.network.diameter * 1000.0);
        for b in sensing::bends(&w.network) {
            println!(
                "bend {} s {:.2}..{:.2} inward ({:+.2} {:+.2} {:+.2}) climbing {}",
                b.index, b.s_start, b.s_end, b.inward.x, b.inward.y, b.inward.z, b.climbing
            );
        }
    }
    let mut last = String::new();
    while info.end.is_none() {
        let ctx = Context {
            obs: &obs,
            env: &env,
        };
        let cmd = policy.act(&ctx).expect("the expert acts");
        let label = format!("{:?}/{}", cmd.skill, policy.activity().unwrap_or_default());
        if label != last || info.steps % every == 0 {
            let w = env.world().expect("reset");
            let s = sensing::sense(w);
            let rear_roll = handoff::focus(&s)
                .map(|b| sensing::rear_roll_error(w, &b).to_degrees().round() as i32);
            let deg = s.joints.map(|q| q.to_degrees().round() as i32);
            let pressed: String = s
                .pressed
                .iter()
                .map(|p| if *p { '#' } else { '.' })
                .collect();
            println!(
                "{:5} {:28} nose {:6.3} tail {:6.3} prog {:6.3} q {:?} w {} roll {:?} rear {:?}",
                info.steps,
                label,
                s.nose_s,
                s.tail_s,
                info.progress_m,
                deg,
                pressed,
                s.front_roll_error.map(|e| e.to_degrees().round() as i32),
                rear_roll,
            );
            last = label;
        }
        let step = env.step(&cmd.actuation).expect("reset above");
        obs = step.obs;
        info = step.info;
    }
    println!(
        "end {:?} {:?} at step {}, progress {:.3}",
        info.end, info.end_detail, info.steps, info.progress_m
    );
}
