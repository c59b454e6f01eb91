//! `pirate table`: the paper's comparison as one Markdown table — each agent on the
//! evaluation pipe (distance, success) and on unseen `dynamic-5-junction` networks (success
//! rate), the same under sensor noise (the pipe then run several times, each with its own
//! noise), and the human operators' trials from the study database.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Context;
use pirate_policies::eval::{evaluate_with_noise, EvalReport};
use pirate_sim::scenario;
use pirate_sim::sensors::NoiseConfig;

use crate::study::StudyDb;

/// Arguments of `pirate table`.
#[derive(clap::Args, Debug)]
pub struct TableArgs {
    /// Agents to compare, in row order.
    #[arg(long, value_delimiter = ',', default_value = "scripted,naive-drive")]
    pub agents: Vec<String>,
    /// The evaluation pipe: one episode without noise (its start does not depend on the
    /// seed), `pipe_runs` under each noise level.
    #[arg(long, default_value = "eval-5-junction")]
    pub eval_scenario: String,
    /// The generator of unseen networks.
    #[arg(long, default_value = "dynamic-5-junction")]
    pub dynamic_scenario: String,
    /// Unseen networks per agent (seeds `first_seed`, `first_seed` + 1, …).
    #[arg(long, default_value_t = 50)]
    pub episodes: u32,
    /// First seed of the unseen networks: the evaluation seeds of `scenarios/README.md`
    /// start at 100 (0–99 are for development; training uses 1000 and above).
    #[arg(long, default_value_t = 100)]
    pub first_seed: u64,
    /// Sensor-noise levels of the robustness table (× a typical sensor error per channel).
    #[arg(long, value_delimiter = ',', default_value = "1,3")]
    pub noise: Vec<f32>,
    /// Unseen networks per agent and noise level.
    #[arg(long, default_value_t = 10)]
    pub noise_episodes: u32,
    /// Runs of the evaluation pipe per agent and noise level, each with the noise of its own
    /// seed (`first_seed`, `first_seed` + 1, …): one noisy run is one draw, which a single
    /// unlucky reading can decide.
    #[arg(long, default_value_t = 10)]
    pub pipe_runs: u32,
    /// The study database whose human trials join the table (default: the server's).
    #[arg(long)]
    pub db: Option<PathBuf>,
    /// Write the Markdown here as well as to stdout.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads (default: the available cores).
    #[arg(long)]
    pub threads: Option<usize>,
}

struct Row {
    agent: String,
    eval: EvalReport,
    dynamic: EvalReport,
}

fn eval(
    scenario: &str,
    agent: &str,
    episodes: u32,
    first_seed: u64,
    noise: NoiseConfig,
    threads: usize,
) -> anyhow::Result<EvalReport> {
    let sc = scenario::find(scenario).with_context(|| format!("scenario `{scenario}`"))?;
    evaluate_with_noise(&sc, agent, episodes, first_seed, threads, noise, |_| {})
        .with_context(|| format!("evaluating `{agent}` on `{scenario}`"))
}

fn row(
    a: &TableArgs,
    agent: &str,
    noise: NoiseConfig,
    dyn_eps: u32,
    threads: usize,
) -> anyhow::Result<Row> {
    let pipe_runs = if noise == NoiseConfig::default() {
        1
    } else {
        a.pipe_runs
    };
    tracing::info!(
        "{agent}: {pipe_runs} × {} and {dyn_eps} × {}",
        a.eval_scenario,
        a.dynamic_scenario
    );
    Ok(Row {
        agent: agent.to_string(),
        eval: eval(
            &a.eval_scenario,
            agent,
            pipe_runs,
            a.first_seed,
            noise,
            threads,
        )?,
        dynamic: eval(
            &a.dynamic_scenario,
            agent,
            dyn_eps,
            a.first_seed,
            noise,
            threads,
        )?,
    })
}

/// The table's pipe columns' headers for `runs` runs of the pipe.
fn pipe_headers(scenario: &str, runs: usize) -> String {
    if runs == 1 {
        format!("`{scenario}` distance (m) | `{scenario}` success")
    } else {
        format!("`{scenario}` mean distance (m), {runs} runs | `{scenario}` runs finished")
    }
}

/// The pipe cells of `report`: the distance and whether it finished for one run, the mean
/// distance and how many of them finished for several.
fn pipe_cells(report: &EvalReport) -> String {
    match report.episodes.as_slice() {
        [e] => format!(
            "{:.2} | {}",
            e.distance_m,
            if e.success { "yes" } else { "no" }
        ),
        runs => format!(
            "{:.2} | {} of {}",
            report.mean_distance_m,
            runs.iter().filter(|e| e.success).count(),
            runs.len()
        ),
    }
}

fn table(a: &TableArgs, rows: &[Row], md: &mut String) {
    let _ = writeln!(
        md,
        "| agent | {} | `{}` success rate ({} unseen seeds from {}) | mean distance (m) |",
        pipe_headers(
            &a.eval_scenario,
            rows.first().map_or(1, |r| r.eval.episodes.len())
        ),
        a.dynamic_scenario,
        rows.first().map_or(0, |r| r.dynamic.episodes.len()),
        a.first_seed
    );
    md.push_str("|---|---|---|---|---|\n");
    for r in rows {
        let _ = writeln!(
            md,
            "| {} | {} | {:.2} | {:.2} |",
            r.agent,
            pipe_cells(&r.eval),
            r.dynamic.success_rate,
            r.dynamic.mean_distance_m
        );
    }
}

/// The table's first sentence: the machine (`describe`) and the worker threads it ran on.
fn measured_on(describe: &str, threads: usize) -> String {
    let plural = if threads == 1 { "" } else { "s" };
    format!("Measured on {describe}, with {threads} worker thread{plural}.")
}

/// Runs `pirate table`.
pub fn run(a: TableArgs) -> anyhow::Result<()> {
    let threads = a
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let mut md = String::new();
    let rows = a
        .agents
        .iter()
        .map(|agent| row(&a, agent, NoiseConfig::default(), a.episodes, threads))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let _ = writeln!(
        md,
        "{} The learned agents' episodes depend on the vector instructions, which choose ONNX \
         inference's matrix kernels.\n",
        measured_on(&super::machine::describe(), threads)
    );
    md.push_str("### Without noise\n\n");
    table(&a, &rows, &mut md);
    let db =
        a.db.clone()
            .unwrap_or_else(|| super::serve::data_dir().join("study.sqlite"));
    md.push_str("\n### Human operators (study database)\n\n");
    match humans(&db, &a.eval_scenario) {
        Ok(Some(line)) => md.push_str(&line),
        Ok(None) => {
            let _ = writeln!(
                md,
                "No human trials on `{}` in `{}` yet.",
                a.eval_scenario,
                db.display()
            );
        }
        Err(e) => {
            let _ = writeln!(
                md,
                "The study database `{}` could not be read: {e:#}.",
                db.display()
            );
        }
    }
    for level in &a.noise {
        let noise = NoiseConfig::scaled(*level);
        let rows = a
            .agents
            .iter()
            .map(|agent| row(&a, agent, noise, a.noise_episodes, threads))
            .collect::<anyhow::Result<Vec<_>>>()?;
        let _ = writeln!(
            md,
            "\n### Sensor noise × {level} (`NoiseConfig::scaled({level})`)\n"
        );
        table(&a, &rows, &mut md);
    }
    if let Some(out) = &a.out {
        std::fs::write(out, &md).with_context(|| format!("cannot write {}", out.display()))?;
    }
    super::output::emit(&md)?;
    Ok(())
}

/// The human row for `scenario`, if the database has human trials on it.
fn humans(db: &std::path::Path, scenario: &str) -> anyhow::Result<Option<String>> {
    if !db.exists() {
        return Ok(None);
    }
    let db = StudyDb::open(db)?;
    let results = db.results(None)?;
    let human = results
        .iter()
        .filter(|r| r.scenario == scenario)
        .flat_map(|r| r.controllers.iter())
        .find(|c| c.controller == crate::protocol::Controller::Human);
    Ok(human.map(|h| {
        format!(
            "| controller | trials | best distance (m) | mean distance (m) | success rate |\n|---|---|---|---|---|\n| human | {} | {:.2} | {:.2} | {:.2} |\n",
            h.trials, h.best_distance_m, h.mean_distance_m, h.success_rate
        )
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    /// `pirate table`'s arguments alone.
    #[derive(clap::Parser)]
    struct Cli {
        #[command(flatten)]
        table: TableArgs,
    }

    #[test]
    fn the_unseen_networks_start_at_the_first_evaluation_seed_unless_told() {
        let a = Cli::parse_from(["table"]).table;
        assert_eq!(a.first_seed, 100);
        let a = Cli::parse_from([
            "table",
            "--first-seed",
            "0",
            "--eval-scenario",
            "straight-2m",
            "--dynamic-scenario",
            "straight-2m",
        ])
        .table;
        let r = row(&a, "naive-drive", NoiseConfig::default(), 2, 1).expect("the row runs");
        let seeds: Vec<u64> = r.dynamic.episodes.iter().map(|e| e.seed).collect();
        assert_eq!(seeds, [0, 1]);
        assert_eq!(r.eval.episodes.len(), 1, "without noise the pipe runs once");
        let mut md = String::new();
        table(&a, &[r], &mut md);
        assert!(md.contains("(2 unseen seeds from 0)"), "{md}");
        assert!(md.contains("`straight-2m` success |"), "{md}");
    }

    #[test]
    fn under_noise_the_pipe_runs_once_per_evaluation_seed_and_reports_the_mean() {
        let a = Cli::parse_from([
            "table",
            "--eval-scenario",
            "straight-2m",
            "--dynamic-scenario",
            "straight-2m",
            "--pipe-runs",
            "3",
        ])
        .table;
        let r = row(&a, "naive-drive", NoiseConfig::scaled(1.0), 1, 1).expect("the row runs");
        let seeds: Vec<u64> = r.eval.episodes.iter().map(|e| e.seed).collect();
        assert_eq!(seeds, [100, 101, 102]);
        let mut md = String::new();
        table(&a, &[r], &mut md);
        assert!(
            md.contains("`straight-2m` mean distance (m), 3 runs | `straight-2m` runs finished"),
            "{md}"
        );
        let finished = md.lines().last().unwrap().split(" | ").nth(2).unwrap();
        assert!(finished.ends_with(" of 3"), "{md}");
    }

    #[test]
    fn the_written_table_names_the_machine_then_each_noise_level() {
        let dir = std::env::temp_dir().join(format!("pirate-table-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let out = dir.join("table.md");
        let db = dir.join("none.sqlite");
        let a = Cli::parse_from([
            "table",
            "--agents",
            "naive-drive",
            "--eval-scenario",
            "straight-2m",
            "--dynamic-scenario",
            "straight-2m",
            "--episodes",
            "1",
            "--noise",
            "1",
            "--noise-episodes",
            "1",
            "--pipe-runs",
            "2",
            "--threads",
            "1",
            "--db",
            db.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .table;
        run(a).expect("the table runs");
        let md = std::fs::read_to_string(&out).unwrap();
        let first = md.lines().next().unwrap_or_default();
        assert!(
            first.starts_with(&format!(
                "Measured on {}, with 1 worker thread. ",
                crate::cli::machine::describe()
            )),
            "{first}"
        );
        assert!(md.contains("### Without noise"), "{md}");
        assert!(md.contains("### Sensor noise × 1"), "{md}");
        assert!(md.contains("| naive-drive |"), "{md}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
