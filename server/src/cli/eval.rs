//! `pirate eval`: run an agent on a scenario for several seeded episodes and report distance
//! travelled and success rate, as a table or one JSON object.

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use pirate_policies::eval::{evaluate, EpisodeResult, EvalReport};
use pirate_policies::registry;
use pirate_sim::scenario;
use serde_json::{json, Value};
use std::io::IsTerminal;
use std::time::Instant;

/// Arguments of `pirate eval`.
#[derive(clap::Args, Debug)]
pub struct EvalArgs {
    /// A bundled scenario's name, or a path to a `.toml` file.
    #[arg(long)]
    pub scenario: String,
    /// The agent's registry name (e.g. `naive-drive`, `random`).
    #[arg(long)]
    pub agent: String,
    /// Number of episodes (at least one).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub episodes: u32,
    /// Seed of the first episode; the others follow as S+1, S+2, …
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Worker threads (default: the available cores).
    #[arg(long)]
    pub threads: Option<usize>,
}

/// Speed and timing of a finished evaluation.
struct Timing {
    threads: usize,
    wall_s: f64,
    real_time_factor_per_core: f64,
}

/// Runs `pirate eval`.
pub fn run(args: EvalArgs) -> anyhow::Result<()> {
    let sc = scenario::find(&args.scenario)
        .with_context(|| format!("cannot evaluate on scenario `{}`", args.scenario))?;
    registry::Registry::bundled()
        .agent(&args.agent)
        .with_context(|| format!("cannot evaluate `{}`", args.agent))?;
    let threads = args
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, args.episodes.max(1) as usize);
    let bar = progress_bar(args.episodes);
    let start = Instant::now();
    let report = evaluate(&sc, &args.agent, args.episodes, args.seed, threads, |_| {
        bar.inc(1)
    })?;
    bar.finish_and_clear();
    let wall_s = start.elapsed().as_secs_f64();
    let timing = Timing {
        threads,
        wall_s,
        real_time_factor_per_core: report.total_sim_s() / wall_s.max(1e-9) / threads as f64,
    };
    let text = if args.json {
        format!("{}\n", report_json(&report, &timing))
    } else {
        report_table(&report, &timing)
    };
    super::output::emit(&text)?;
    Ok(())
}

/// A progress bar on stderr when it is a terminal, hidden otherwise.
fn progress_bar(episodes: u32) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(u64::from(episodes));
    let style = ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} episodes")
        .expect("valid progress template")
        .progress_chars("=> ");
    bar.set_style(style);
    bar
}

/// An `f32` as an `f64` rounded to millimetres (or milliseconds).
fn r3(x: f32) -> f64 {
    (f64::from(x) * 1e3).round() / 1e3
}

/// The `--json` document: the report with rounded figures, plus timing.
fn report_json(report: &EvalReport, timing: &Timing) -> Value {
    let episodes: Vec<Value> = report
        .episodes
        .iter()
        .map(|e| {
            json!({
                "seed": e.seed,
                "distance_m": r3(e.distance_m),
                "success": e.success,
                "steps": e.steps,
                "sim_s": r3(e.sim_s),
                "reason": e.reason,
                "detail": e.detail,
                "ended_at": e.ended_at,
                "activity": e.activity,
                "bends": e.bends,
            })
        })
        .collect();
    json!({
        "agent": report.agent,
        "scenario": report.scenario,
        "episodes": episodes,
        "mean_distance_m": r3(report.mean_distance_m),
        "success_rate": r3(report.success_rate),
        "bend_kinds": report.bend_tally(),
        "threads": timing.threads,
        "wall_s": (timing.wall_s * 1e3).round() / 1e3,
        "real_time_factor": (timing.real_time_factor_per_core * 10.0).round() / 10.0,
    })
}

/// The readable report: one row per episode, then the aggregates.
fn report_table(report: &EvalReport, timing: &Timing) -> String {
    let mut out = format!("{} on {}\n\n", report.agent, report.scenario);
    out.push_str(&format!(
        "{:>6}  {:>12}  {:>7}  {:>6}  {:>8}  {}\n",
        "SEED", "DISTANCE [m]", "SUCCESS", "STEPS", "SIM [s]", "REASON"
    ));
    for e in &report.episodes {
        out.push_str(&format!(
            "{:>6}  {:>12.3}  {:>7}  {:>6}  {:>8.2}  {}{}\n",
            e.seed,
            e.distance_m,
            if e.success { "yes" } else { "no" },
            e.steps,
            e.sim_s,
            e.reason_text(),
            if e.success {
                String::new()
            } else {
                where_text(e)
            }
        ));
    }
    let tally = report.bend_tally();
    if !tally.is_empty() {
        let w = tally
            .iter()
            .map(|t| t.kind.chars().count())
            .fold(14, usize::max);
        out.push_str(&format!(
            "\n{:<w$}  {:>8}  {:>6}  {:>7}\n",
            "BEND KIND", "ATTEMPTS", "PASSED", "RATE"
        ));
        for t in &tally {
            out.push_str(&format!(
                "{:<w$}  {:>8}  {:>6}  {:>6.1}%\n",
                t.kind,
                t.attempts,
                t.passed,
                100.0 * f64::from(t.passed) / f64::from(t.attempts.max(1))
            ));
        }
    }
    out.push_str(&format!(
        "\nmean distance  {:.3} m\nsuccess rate   {:.1} % ({} of {})\n",
        report.mean_distance_m,
        report.success_rate * 100.0,
        report.episodes.iter().filter(|e| e.success).count(),
        report.episodes.len()
    ));
    out.push_str(&format!(
        "wall time      {:.2} s on {} thread(s), {:.1}x real time per core\n",
        timing.wall_s, timing.threads, timing.real_time_factor_per_core
    ));
    out
}

/// Where a failed episode ended, for its table row: ` at segment 3 (bend left 1D) in
/// enter-turn: clamp_front`.
fn where_text(e: &EpisodeResult) -> String {
    let place = match &e.ended_at.bend {
        Some(b) => format!("bend {}", b.label()),
        None => e.ended_at.kind.to_string(),
    };
    let mut text = format!(" at segment {} ({place})", e.ended_at.segment);
    if let Some(a) = &e.activity {
        text.push_str(&format!(" in {a}"));
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;
    use pirate_policies::outcome::{BendKind, BendOutcome, Place};
    use pirate_sim::env::EndReason;

    fn kind() -> BendKind {
        BendKind {
            direction: "left".into(),
            radius_d: 1.0,
            climbing: false,
        }
    }

    fn bend(passed: bool) -> BendOutcome {
        BendOutcome {
            segment: 1,
            kind: kind(),
            passed,
        }
    }

    fn fake() -> (EvalReport, Timing) {
        let episodes = vec![
            EpisodeResult {
                seed: 3,
                distance_m: 1.234_567,
                success: true,
                steps: 200,
                sim_s: 10.0,
                reason: EndReason::Success,
                detail: None,
                ended_at: Place {
                    segment: 2,
                    kind: "straight",
                    bend: None,
                },
                activity: None,
                bends: vec![bend(true)],
            },
            EpisodeResult {
                seed: 4,
                distance_m: 0.5,
                success: false,
                steps: 400,
                sim_s: 20.0,
                reason: EndReason::StepLimit,
                detail: None,
                ended_at: Place {
                    segment: 1,
                    kind: "bend",
                    bend: Some(kind()),
                },
                activity: Some("enter-turn: clamp_front".into()),
                bends: vec![bend(false)],
            },
        ];
        let timing = Timing {
            threads: 2,
            wall_s: 1.5,
            real_time_factor_per_core: 10.0,
        };
        (EvalReport::new("naive-drive", "pipe", episodes), timing)
    }

    #[test]
    fn json_has_every_field() {
        let (report, timing) = fake();
        let j = report_json(&report, &timing);
        assert_eq!(j["agent"], "naive-drive");
        assert_eq!(j["scenario"], "pipe");
        assert_eq!(j["episodes"][0]["distance_m"], 1.235);
        assert_eq!(j["episodes"][1]["reason"], "step_limit");
        for key in ["seed", "distance_m", "success", "steps", "sim_s", "reason"] {
            assert!(j["episodes"][0].get(key).is_some(), "episode lacks {key}");
        }
        assert_eq!(j["success_rate"], 0.5);
        assert_eq!(j["mean_distance_m"], 0.867);
        assert_eq!(j["real_time_factor"], 10.0);
        assert_eq!(j["wall_s"], 1.5);
    }

    #[test]
    fn table_has_a_row_per_episode_and_the_aggregates() {
        let (report, timing) = fake();
        let text = report_table(&report, &timing);
        assert!(
            text.contains("1.235") && text.contains("step_limit"),
            "{text}"
        );
        assert!(text.contains("success rate   50.0 % (1 of 2)"), "{text}");
        assert!(
            text.contains("step_limit at segment 1 (bend left 1D) in enter-turn: clamp_front"),
            "{text}"
        );
        assert!(
            text.contains("left 1D                2       1    50.0%"),
            "{text}"
        );
    }

    #[test]
    fn a_long_bend_kind_widens_its_column() {
        let (mut report, timing) = fake();
        for e in &mut report.episodes {
            for b in &mut e.bends {
                b.kind.climbing = true;
            }
        }
        let text = report_table(&report, &timing);
        assert!(
            text.contains("BEND KIND         ATTEMPTS  PASSED     RATE\nleft 1D climbing         2       1    50.0%"),
            "{text}"
        );
    }

    #[test]
    fn json_says_where_a_failure_ended_and_tallies_the_bends() {
        let (report, timing) = fake();
        let j = report_json(&report, &timing);
        assert_eq!(j["episodes"][1]["ended_at"]["segment"], 1);
        assert_eq!(j["episodes"][1]["ended_at"]["bend"]["direction"], "left");
        assert_eq!(j["episodes"][1]["activity"], "enter-turn: clamp_front");
        assert_eq!(j["bend_kinds"][0]["kind"], "left 1D");
        assert_eq!(j["bend_kinds"][0]["attempts"], 2);
        assert_eq!(j["bend_kinds"][0]["passed"], 1);
    }
}
