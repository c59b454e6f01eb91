//! A training run end to end on the real pipe: PPO updates, the learning curve, a resumed
//! run, the exported ONNX model driving the robot through tract; and the curve plot.

use pirate_learn::curve::CURVE_COLUMNS;
use pirate_learn::plot::{plot, Group};
use pirate_learn::run::{env_config, train};
use pirate_learn::{LearnError, TrainConfig};
use pirate_policies::eval::run_episode;
use pirate_policies::onnx;
use pirate_sim::scenario;
use pirate_tests::temp_dir;

fn config(steps: u64) -> TrainConfig {
    TrainConfig::from_toml(&format!(
        r#"
name = "tiny-srl"
regime = "srl"
seed = 9
total_steps = {steps}
num_envs = 2
checkpoint_every = 1
[env]
scenarios = ["straight-2m"]
state_set = "kinematic"
max_steps = 60
[ppo]
lr = 3e-4
train_batch = 100
minibatch = 50
epochs = 2
[net]
trunk = 32
branch = [32, 16]
"#
    ))
    .unwrap()
}

/// Trains `config` to its end in `dir/run`, exporting into `dir/models`.
fn train_to_end(config: &TrainConfig, dir: &std::path::Path) -> pirate_learn::run::RunOutcome {
    let models = dir.join("models");
    train(
        config,
        &dir.join("run"),
        Some(&models),
        "test",
        "inline",
        |_, _| {},
        || false,
    )
    .unwrap()
}

/// Trains `config` in `run_dir` to its end without exporting; the error, if it is refused.
fn refusal(config: &TrainConfig, run_dir: &std::path::Path) -> Option<LearnError> {
    train(config, run_dir, None, "test", "inline", |_, _| {}, || false).err()
}

#[test]
fn a_run_trains_resumes_and_exports_a_model_that_drives() {
    let tmp = temp_dir("learning");
    let dir = tmp.path();
    let (run_dir, models) = (dir.join("run"), dir.join("models"));
    // Stopped after one of its two updates: checkpointed, not exported.
    let done = std::cell::Cell::new(0);
    let stopped = train(
        &config(200),
        &run_dir,
        Some(&models),
        "test",
        "inline",
        |_, _| done.set(done.get() + 1),
        || done.get() >= 1,
    )
    .unwrap();
    assert_eq!((stopped.steps, stopped.card.is_none()), (100, true));
    // Run again, it resumes at update 2 and exports.
    let mut updates = Vec::new();
    let first = train(
        &config(200),
        &run_dir,
        Some(&models),
        "test",
        "inline",
        |s, _| updates.push(s.update),
        || false,
    )
    .unwrap();
    assert_eq!((first.steps, updates), (200, vec![2]));
    assert!(first.card.is_some(), "a finished run exports");
    // A checkpoint of another configuration is refused, not silently mixed in.
    let mut other = config(200);
    other.seed = 10;
    let refused = refusal(&other, &run_dir);
    assert!(
        matches!(refused, Some(LearnError::CheckpointMismatch { .. })),
        "{refused:?}"
    );
    // Raising total_steps extends the finished run.
    let mut extended = Vec::new();
    let longer = train(
        &config(300),
        &run_dir,
        None,
        "test",
        "inline",
        |s, _| extended.push(s.update),
        || false,
    )
    .unwrap();
    assert_eq!((longer.steps, extended), (300, vec![3]));
    let curve = std::fs::read_to_string(run_dir.join("curve.csv")).unwrap();
    let lines: Vec<&str> = curve.lines().collect();
    assert_eq!(lines[0], CURVE_COLUMNS.join(","));
    assert_eq!(lines.len(), 4, "{curve}");
    // The exported model loads through the ONNX contract and drives an episode.
    let card = first.card.unwrap();
    let mut policy = onnx::load_policy(&card).unwrap();
    let sc = scenario::find("straight-2m").unwrap();
    let result = run_episode(&sc, &env_config(&config(200)), policy.as_mut(), 3).unwrap();
    assert_eq!(result.steps, 60);
    assert!(result.distance_m.is_finite());
}

/// The observation statistics' count in the checkpoint of the run in `dir`.
fn norm_count(dir: &std::path::Path) -> f64 {
    let state = std::fs::read_to_string(dir.join("run").join(pirate_learn::checkpoint::STATE_FILE))
        .unwrap();
    let state: serde_json::Value = serde_json::from_str(&state).unwrap();
    state["norm"]["count"].as_f64().unwrap()
}

#[test]
fn a_curriculum_stage_starts_from_an_earlier_runs_policy_and_counts_its_steps() {
    let tmp = temp_dir("learning-stage");
    let (first, second) = (tmp.path().join("first"), tmp.path().join("second"));
    let earlier = train_to_end(&config(100), &first);
    let mut stage = config(100);
    stage.name = "tiny-srl-stage".into();
    stage.seed = 10;
    stage.start_from = Some(first.join("run").display().to_string());
    let later = train_to_end(&stage, &second);
    // The observation statistics carry over: the stage folds its steps into the earlier ones.
    let (before, after) = (norm_count(&first), norm_count(&second));
    assert!(
        before >= 100.0 && after >= before + 100.0,
        "{before} {after}"
    );
    assert!(later.wall_s >= earlier.wall_s);
    assert_eq!(
        (later.steps, later.earlier_steps, earlier.earlier_steps),
        (100, 100, 0),
        "the stage's own steps, the earlier run's, and none before a first run"
    );
    let card: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(later.card.unwrap()).unwrap()).unwrap();
    assert_eq!(card["training"]["steps"], 200, "{card}");
    assert!(
        card["notes"].as_str().unwrap().contains("curriculum stage"),
        "{card}"
    );
    // A stage of another network is refused, naming the field.
    let mut wider = stage.clone();
    wider.net.trunk = 16;
    let refused = refusal(&wider, &tmp.path().join("third"));
    assert!(
        matches!(
            refused,
            Some(LearnError::StageMismatch { field: "net", .. })
        ),
        "{refused:?}"
    );
}

/// The learning-curve plot of two seeds' `curve.csv` (the training run's columns).
#[test]
#[cfg_attr(
    no_font,
    ignore = "needs the plots' font: apt-get install fonts-dejavu-core"
)]
fn learning_curves_plot_to_a_png() {
    let tmp = temp_dir("plot");
    let columns = CURVE_COLUMNS.len();
    let runs = (0..2)
        .map(|seed| {
            let run = tmp.path().join(format!("seed-{seed}"));
            std::fs::create_dir_all(&run).unwrap();
            let mut curve = format!("{}\n", CURVE_COLUMNS.join(","));
            for update in 1..=5u32 {
                let mut row = vec![update.to_string(), (100 * update).to_string()];
                row.extend((2..columns).map(|_| format!("{:.2}", 0.1 * f64::from(update + seed))));
                curve.push_str(&row.join(","));
                curve.push('\n');
            }
            std::fs::write(run.join("curve.csv"), curve).unwrap();
            run
        })
        .collect();
    let png = tmp.path().join("curve.png");
    let group = Group {
        label: "tiny".into(),
        runs,
    };
    plot(&[group], "mean_reward", "tiny", 1, &png).unwrap();
    assert!(std::fs::metadata(&png).unwrap().len() > 5_000);
}

#[test]
fn an_hrl_simul_run_exports_a_master_and_its_three_skills() {
    let tmp = temp_dir("simul");
    let dir = tmp.path();
    let config = TrainConfig::from_toml(
        r#"
name = "tiny-simul"
regime = "hrl-simul"
total_steps = 80
num_envs = 2
master_batch = 2
[env]
scenarios = ["straight-2m"]
state_set = "kinematic"
max_steps = 50
[ppo]
train_batch = 80
minibatch = 40
epochs = 1
[net]
trunk = 16
branch = [16]
"#,
    )
    .unwrap();
    let models = dir.join("models");
    let out = train_to_end(&config, dir);
    let card = out.card.unwrap();
    assert!(card.ends_with("tiny-simul.json"));
    let text = std::fs::read_to_string(&card).unwrap();
    assert!(
        text.contains("\"enter-turn\": \"tiny-simul-enter-turn\""),
        "{text}"
    );
    onnx::load_master(&card).unwrap();
    for skill in ["clamp-drive", "enter-turn", "exit-turn"] {
        let path = models.join(format!("tiny-simul-{skill}.json"));
        onnx::load_policy(&path).unwrap();
        assert!(std::fs::read_to_string(&path)
            .unwrap()
            .contains(&format!("\"skill\": \"{skill}\"")));
    }
}

/// A tiny warm-started run: `regime`-specific lines, behaviour cloning of the scripted expert
/// in two rounds of 60 labels (the expert's, then the clone's), then PPO; returns the rounds
/// of the run directory's warm-start report and the card text.
fn warm_started(name: &str, lines: &str) -> (Vec<serde_json::Value>, String) {
    let tmp = temp_dir(name);
    let dir = tmp.path();
    let config = TrainConfig::from_toml(&format!(
        r#"
name = "{name}"
total_steps = 40
num_envs = 2
{lines}
[ppo]
train_batch = 40
minibatch = 20
epochs = 1
[net]
trunk = 16
branch = [16]
[warm_start]
expert = "scripted"
steps = 120
rounds = 2
noise = 0.1
epochs = 40
"#
    ))
    .unwrap();
    let run_dir = dir.join("run");
    let out = train(
        &config,
        &run_dir,
        Some(&dir.join("models")),
        "test",
        "inline",
        |_, _| {},
        || false,
    )
    .unwrap();
    let report = std::fs::read_to_string(run_dir.join("warm_start.json")).unwrap();
    let card = std::fs::read_to_string(out.card.unwrap()).unwrap();
    let rounds: Vec<serde_json::Value> = serde_json::from_str(&report).unwrap();
    assert_eq!(rounds.len(), 2);
    assert_eq!(
        (&rounds[0]["driver"], &rounds[1]["driver"]),
        (&"expert".into(), &"clone".into())
    );
    assert_eq!(
        (&rounds[0]["steps"], &rounds[1]["steps"]),
        (&60.into(), &60.into())
    );
    (rounds, card)
}

#[test]
fn a_skill_is_warm_started_by_cloning_the_scripted_skill_within_whole_tasks() {
    let (rounds, card) = warm_started(
        "tiny-bc-enter-turn",
        r#"regime = "skill"
skill = "enter-turn"
[env]
scenarios = ["static-3-junction"]
state_set = "kinematic"
max_steps = 3000
within = "scripted"
within_skills_from = "scripted""#,
    );
    assert!(rounds[1]["nll"].as_f64().unwrap().is_finite());
    assert!(card.contains("behaviour cloning"), "{card}");
}

#[test]
fn a_master_is_warm_started_by_cloning_the_rule_based_masters_choices() {
    let (rounds, card) = warm_started(
        "tiny-bc-master",
        r#"regime = "master"
skills_from = "scripted"
[env]
scenarios = ["static-3-junction"]
state_set = "kinematic"
max_steps = 3000"#,
    );
    // Three skills, so a knowing clone beats ln 3.
    assert!(rounds[1]["nll"].as_f64().unwrap() < 1.0, "{rounds:?}");
    assert!(card.contains("\"role\": \"master\""), "{card}");
}

/// A visual Enter Turn run in the robot frame, on stretches from the scripted host's
/// hand-overs, starting at the holding posture: it exports a card that names its frame, the
/// model drives in an env of that layout, and an env of the other layout is refused by name.
#[test]
fn a_robot_frame_skill_trains_on_stretches_and_runs_only_in_its_own_layout() {
    let tmp = temp_dir("robot-frame");
    let dir = tmp.path();
    let config = TrainConfig::from_toml(
        r#"
name = "tiny-robot-enter-turn"
regime = "skill"
skill = "enter-turn"
total_steps = 60
num_envs = 2
[env]
scenarios = ["skill-stretches"]
state_set = "visual"
frame = "robot"
depth = { width = 16, height = 16 }
within = "scripted"
[env.stretch]
max_steps = 20
[ppo]
train_batch = 60
minibatch = 30
epochs = 1
[net]
trunk = 16
branch = [16]
conv_dense = 8
start_holding = true
"#,
    )
    .unwrap();
    let out = train_to_end(&config, dir);
    let card_path = out.card.unwrap();
    let card = onnx::card::ModelCard::load(&card_path).unwrap();
    assert_eq!(card.frame, pirate_sim::env::Frame::Robot);
    assert_eq!(card.obs_len, 89 + 256);
    let mut policy = onnx::load_policy(&card_path).unwrap();
    let sc = scenario::find("bend-1d").unwrap();
    let own = env_config(&config);
    let result = run_episode(&sc, &own, policy.as_mut(), 3).unwrap();
    assert!(result.distance_m.is_finite());
    let world = pirate_sim::env::EnvConfig {
        frame: pirate_sim::env::Frame::World,
        ..own
    };
    let refused = run_episode(&sc, &world, policy.as_mut(), 3).unwrap();
    assert_eq!(refused.reason, pirate_sim::env::EndReason::PolicyError);
    let detail = refused.detail.unwrap_or_default();
    assert!(detail.contains("345"), "{detail}");
}
