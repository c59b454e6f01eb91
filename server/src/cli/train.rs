//! `pirate train`: PPO runs from a TOML config with a progress bar, checkpoints and resume;
//! `pirate train plot` draws learning curves over seeds; `pirate train grid` runs the
//! paper's Table III grid search.

use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};
use pirate_learn::curve::{self, CURVE_FILE};
use pirate_learn::plot::{self, Group};
use pirate_learn::run::{self, RunOutcome};
use pirate_learn::{TrainConfig, UpdateStats};

/// Arguments of `pirate train`.
#[derive(clap::Args, Debug)]
#[command(args_conflicts_with_subcommands = true)]
pub struct TrainArgs {
    /// Plot curves or run the grid search instead of one run.
    #[command(subcommand)]
    pub command: Option<TrainCommand>,
    /// The run.
    #[command(flatten)]
    pub run: RunArgs,
}

/// The other things `pirate train` does.
#[derive(clap::Subcommand, Debug)]
pub enum TrainCommand {
    /// Plot a `curve.csv` column (mean ± std over seeds) of groups of runs to a PNG.
    Plot(PlotArgs),
    /// Run the paper's Table III grid (learning rate; clip × λ × entropy; batch × minibatch),
    /// each variant for `--steps`, and print the final mean reward of each.
    Grid(GridArgs),
}

/// One training run.
#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// The run's TOML config (see `policies/configs/`).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Override the config's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Override the config's `total_steps`.
    #[arg(long)]
    pub steps: Option<u64>,
    /// Run directory (checkpoint, curve.csv); an existing checkpoint there is resumed.
    /// Default: `runs/NAME/seed-SEED`.
    #[arg(long)]
    pub run_dir: Option<PathBuf>,
    /// Where the finished model and card go. Default: `policies/models`, unless the card of
    /// the same name there was trained from another config (then `RUN_DIR/model`).
    /// `--no-export` skips.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Do not export when finished.
    #[arg(long)]
    pub no_export: bool,
    /// Stop (checkpointed, resumable) after this many minutes. Ctrl-C or SIGTERM stops the
    /// same way after the current update; a second one quits at once.
    #[arg(long)]
    pub max_minutes: Option<f64>,
}

/// Arguments of `pirate train plot`.
#[derive(clap::Args, Debug)]
pub struct PlotArgs {
    /// A group: `LABEL=RUN[,RUN…]`, one run per seed (a run directory or a `curve.csv` copy);
    /// repeat for more curves.
    #[arg(long = "group", required = true)]
    pub groups: Vec<String>,
    /// The `curve.csv` column to plot.
    #[arg(long, default_value = "mean_reward")]
    pub column: String,
    /// Title of the plot.
    #[arg(long, default_value = "Learning curves")]
    pub title: String,
    /// Smooth each run first by the mean of its last N updates (1: as logged).
    #[arg(long, default_value_t = 1)]
    pub smooth: usize,
    /// The PNG to write.
    #[arg(long)]
    pub out: PathBuf,
}

/// Arguments of `pirate train grid`.
#[derive(clap::Args, Debug)]
pub struct GridArgs {
    /// The base TOML config.
    #[arg(long)]
    pub config: PathBuf,
    /// Steps per variant.
    #[arg(long, default_value_t = 20_000)]
    pub steps: u64,
    /// Directory of the variants' runs.
    #[arg(long, default_value = "runs/grid")]
    pub dir: PathBuf,
}

/// Runs `pirate train`.
pub fn run(args: TrainArgs) -> anyhow::Result<()> {
    one_candle_thread();
    match args.command {
        Some(TrainCommand::Plot(p)) => plot_run(p),
        Some(TrainCommand::Grid(g)) => grid(g),
        None => one_run(args.run),
    }
}

/// Candle (the trainer's tensors) takes its thread count from `RAYON_NUM_THREADS` at every
/// matrix product, and without it parses `/proc/cpuinfo` each time. Unset, it is set to 1
/// here, before any thread starts: the networks' products are small, the env threads keep
/// the cores busy during collection, and a second candle thread spin-waits whenever another
/// process holds the other core (measured: one thread trains faster on this 2-core
/// machine). Set it to use more.
fn one_candle_thread() {
    if std::env::var_os("RAYON_NUM_THREADS").is_none() {
        std::env::set_var("RAYON_NUM_THREADS", "1");
    }
}

fn load(path: &Path, seed: Option<u64>, steps: Option<u64>) -> anyhow::Result<TrainConfig> {
    let mut c = TrainConfig::load(path)?;
    if let Some(s) = seed {
        c.seed = s;
    }
    if let Some(s) = steps {
        c.total_steps = s;
    }
    c.validate().map_err(|e| e.in_config_file(path))?;
    Ok(c)
}

/// The command line as it would be typed from the repository root.
fn command_line() -> String {
    let args: Vec<String> = std::env::args().skip(1).collect();
    format!("cargo run --release -- {}", args.join(" "))
}

fn bar(total: u64) -> ProgressBar {
    let pb = ProgressBar::new(total);
    pb.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} steps · ETA {eta} · {msg}",
        )
        .expect("a valid template"),
    );
    pb
}

fn message(s: &UpdateStats) -> String {
    let climbs = if s.climb_success_rate.is_finite() {
        format!(" (climb alignments {:.0}%)", 100.0 * s.climb_success_rate)
    } else {
        String::new()
    };
    format!(
        "update {} · episode reward {:.2} · distance {:.2} m · success {:.0}%{climbs} · {:.0} steps/s ({:.0}% learning)",
        s.update,
        s.mean_reward,
        s.mean_distance_m,
        100.0 * s.success_rate,
        s.steps_per_s,
        100.0 * s.learn_frac
    )
}

fn one_run(args: RunArgs) -> anyhow::Result<()> {
    let path = args
        .config
        .ok_or_else(|| anyhow::anyhow!("give --config FILE (or a subcommand: plot, grid)"))?;
    let config = load(&path, args.seed, args.steps)?;
    let run_dir = args
        .run_dir
        .unwrap_or_else(|| PathBuf::from(format!("runs/{}/seed-{}", config.name, config.seed)));
    let out = match (args.no_export, args.out) {
        (true, _) => None,
        (false, Some(out)) => Some(out),
        (false, None) => {
            let out = default_out(Path::new(BUNDLED), &config.name, &path, &run_dir);
            if out != Path::new(BUNDLED) {
                tracing::info!(
                    "the bundled {} came from another config: exporting to {} when finished (`--out {BUNDLED}` replaces it)",
                    config.name,
                    out.display()
                );
            }
            Some(out)
        }
    };
    let deadline = args
        .max_minutes
        .map(|m| Instant::now() + Duration::from_secs_f64(m * 60.0));
    let interrupted = super::signal::stop_flag("stopping after this update, with a checkpoint")?;
    tracing::info!(run = %run_dir.display(), config = %path.display(), "training {}", config.name);
    let pb = bar(config.total_steps);
    let outcome = run::train(
        &config,
        &run_dir,
        out.as_deref(),
        &command_line(),
        &path.display().to_string(),
        |s, _| {
            pb.set_position(s.steps.min(config.total_steps));
            pb.set_message(message(s));
        },
        || interrupted.load(Ordering::SeqCst) || deadline.is_some_and(|d| Instant::now() >= d),
    );
    pb.finish();
    let outcome = outcome?;
    println!("{}", closing_line(&config.name, &outcome, &run_dir));
    match outcome.card {
        Some(card) => println!("exported {}", card.display()),
        None if outcome.steps < config.total_steps => {
            println!("stopped before total_steps; run the same command again to resume")
        }
        None => {}
    }
    Ok(())
}

/// The bundled models' directory, where a run exports by default.
const BUNDLED: &str = "policies/models";

/// Where a run of the config at `config` exports without `--out`: `bundled`, unless the card
/// of the same name there was trained from another config, then `RUN_DIR/model`. An
/// experiment that shares an agent's name (a curriculum stage, a variant) so cannot replace
/// the bundled model just by finishing; a card that does not read is replaced as before.
fn default_out(bundled: &Path, name: &str, config: &Path, run_dir: &Path) -> PathBuf {
    let trained_from = std::fs::read_to_string(bundled.join(format!("{name}.json")))
        .ok()
        .and_then(|text| serde_json::from_str::<serde_json::Value>(&text).ok())
        .and_then(|card| card["training"]["config"].as_str().map(PathBuf::from));
    match trained_from {
        Some(from) if !same_file(&from, config) => run_dir.join("model"),
        _ => bundled.to_path_buf(),
    }
}

/// Whether `a` and `b` name the same file (as given, or once both resolve).
fn same_file(a: &Path, b: &Path) -> bool {
    a == b
        || matches!(
            (a.canonicalize(), b.canonicalize()),
            (Ok(a), Ok(b)) if a == b
        )
}

/// What a finished (or stopped) run prints last: its steps and wall time, and for a
/// curriculum stage the earlier run's steps, whose wall time the total includes.
fn closing_line(name: &str, outcome: &RunOutcome, run_dir: &Path) -> String {
    let (steps, wall) = (outcome.steps, outcome.wall_s);
    let trained = match outcome.earlier_steps {
        0 => format!("{steps} steps in {wall:.0} s of training"),
        earlier => format!(
            "{steps} steps after the {earlier} of the run it started from ({} in all), in {wall:.0} s of training over both",
            steps + earlier
        ),
    };
    format!("{name}: {trained}; run directory {}", run_dir.display())
}

fn plot_run(args: PlotArgs) -> anyhow::Result<()> {
    let groups = args
        .groups
        .iter()
        .map(|g| {
            let (label, runs) = g
                .split_once('=')
                .ok_or_else(|| anyhow::anyhow!("--group `{g}` is not LABEL=RUN[,RUN…]"))?;
            Ok(Group {
                label: label.to_string(),
                runs: runs.split(',').map(PathBuf::from).collect(),
            })
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    plot::plot(&groups, &args.column, &args.title, args.smooth, &args.out)?;
    println!("wrote {}", args.out.display());
    Ok(())
}

/// A grid variant: its tag and how it changes the base config.
type Variant = (String, Box<dyn Fn(&mut TrainConfig)>);

/// The paper's Table III grid: `(tag, edit)` per variant.
fn grid_variants() -> Vec<Variant> {
    let mut v: Vec<Variant> = Vec::new();
    for lr in [1e-4, 1e-5, 1e-6] {
        v.push((format!("lr-{lr:e}"), Box::new(move |c| c.ppo.lr = lr)));
    }
    for clip in [0.1, 0.2] {
        for lambda in [0.99, 0.95] {
            for ent in [0.005, 0.01] {
                v.push((
                    format!("clip-{clip}-lambda-{lambda}-ent-{ent}"),
                    Box::new(move |c| {
                        c.ppo.clip = clip;
                        c.ppo.gae_lambda = lambda;
                        c.ppo.entropy = ent;
                    }),
                ));
            }
        }
    }
    for batch in [500, 1000, 2000] {
        for mb in [300, 100] {
            v.push((
                format!("batch-{batch}-mb-{mb}"),
                Box::new(move |c| {
                    c.ppo.train_batch = batch;
                    c.ppo.minibatch = mb;
                }),
            ));
        }
    }
    v
}

fn grid(args: GridArgs) -> anyhow::Result<()> {
    let base = load(&args.config, None, Some(args.steps))?;
    let mut rows = Vec::new();
    for (tag, edit) in grid_variants() {
        let mut c = base.clone();
        edit(&mut c);
        c.validate()?;
        let dir = args.dir.join(&tag);
        let pb = bar(c.total_steps);
        pb.set_prefix(tag.clone());
        let outcome = run::train(
            &c,
            &dir,
            None,
            "",
            "",
            |s, _| {
                pb.set_position(s.steps.min(c.total_steps));
                pb.set_message(format!("{tag}: {}", message(s)));
            },
            || false,
        );
        pb.finish_and_clear();
        outcome?;
        let curve = curve::read_column(&dir.join(CURVE_FILE), "mean_reward")?;
        let tail: Vec<f64> = curve.iter().rev().take(5).map(|p| p.1).collect();
        let score = tail.iter().sum::<f64>() / tail.len().max(1) as f64;
        println!("{tag:<40} final mean reward {score:.3}");
        rows.push((tag, score));
    }
    rows.sort_by(|a, b| b.1.total_cmp(&a.1));
    if let Some((tag, score)) = rows.first() {
        println!("best: {tag} ({score:.3})");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_progress_line_shows_climb_alignments_only_in_runs_that_have_them() {
        let mut s = UpdateStats {
            update: 7,
            steps: 14336,
            episodes: 40,
            mean_reward: 1.5,
            mean_distance_m: 2.0,
            success_rate: 0.55,
            climb_success_rate: 0.4,
            policy_loss: 0.0,
            value_loss: 0.0,
            entropy: 0.0,
            approx_kl: 0.0,
            clip_frac: 0.0,
            steps_per_s: 600.0,
            learn_frac: 0.5,
            mean_terms: [0.0; 6],
        };
        let line = message(&s);
        assert!(
            line.contains("success 55% (climb alignments 40%) · 600 steps/s"),
            "{line}"
        );
        s.climb_success_rate = f32::NAN;
        let line = message(&s);
        assert!(line.contains("success 55% · 600 steps/s"), "{line}");
    }

    #[test]
    fn a_run_exports_beside_its_checkpoint_where_the_bundled_card_came_from_another_config() {
        let bundled = tempfile::tempdir().unwrap();
        let run_dir = Path::new("runs/x/seed-1");
        let ours = bundled.path().join("ours.toml");
        std::fs::write(&ours, "").unwrap();
        let card = |config: &Path| {
            let text = serde_json::json!({ "name": "a", "training": { "config": config } });
            std::fs::write(bundled.path().join("a.json"), text.to_string()).unwrap();
        };
        let out = |config: &Path| default_out(bundled.path(), "a", config, run_dir);
        assert_eq!(out(&ours), bundled.path(), "no card yet");
        card(Path::new("policies/configs/other.toml"));
        assert_eq!(out(&ours), run_dir.join("model"));
        card(&ours);
        assert_eq!(out(&ours), bundled.path());
        let spelled_otherwise = bundled.path().join(".").join("ours.toml");
        assert_eq!(out(&spelled_otherwise), bundled.path());
        std::fs::write(bundled.path().join("a.json"), "not json").unwrap();
        assert_eq!(out(&ours), bundled.path(), "an unreadable card is replaced");
    }

    #[test]
    fn a_curriculum_stage_closes_with_its_own_and_the_earlier_runs_steps() {
        let dir = Path::new("runs/x");
        let mut outcome = RunOutcome {
            steps: 1000,
            earlier_steps: 0,
            wall_s: 61.4,
            card: None,
        };
        assert_eq!(
            closing_line("a", &outcome, dir),
            "a: 1000 steps in 61 s of training; run directory runs/x"
        );
        outcome.earlier_steps = 3000;
        assert_eq!(
            closing_line("a", &outcome, dir),
            "a: 1000 steps after the 3000 of the run it started from (4000 in all), in 61 s of training over both; run directory runs/x"
        );
    }

    #[test]
    fn the_grid_is_table_iii() {
        let base = TrainConfig::from_toml(
            "name = \"g\"\nregime = \"srl\"\ntotal_steps = 10\n[env]\nscenarios = [\"straight-2m\"]\nstate_set = \"kinematic\"\n",
        )
        .unwrap();
        let variants = grid_variants();
        assert_eq!(variants.len(), 3 + 2 * 2 * 2 + 3 * 2);
        let edited: Vec<TrainConfig> = variants
            .iter()
            .map(|(_, edit)| {
                let mut c = base.clone();
                edit(&mut c);
                c.validate().unwrap();
                c
            })
            .collect();
        let lrs: Vec<f64> = edited[..3].iter().map(|c| c.ppo.lr).collect();
        assert_eq!(lrs, vec![1e-4, 1e-5, 1e-6]);
        assert!(edited
            .iter()
            .any(|c| (c.ppo.clip, c.ppo.gae_lambda, c.ppo.entropy) == (0.1, 0.95, 0.01)));
        assert!(edited
            .iter()
            .any(|c| (c.ppo.train_batch, c.ppo.minibatch) == (2000, 100)));
        let tags: std::collections::HashSet<&String> = variants.iter().map(|(t, _)| t).collect();
        assert_eq!(
            tags.len(),
            variants.len(),
            "each variant has its own run directory"
        );
    }
}
