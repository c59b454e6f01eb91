//! Checks a scenario's `[[expect]]` entries against evaluation reports: the regression suite's
//! judge, so a scenario file with expectations is a test case by itself.
//!
//! Distance bounds hold for every episode (the worst one is reported); `success` must hold for
//! every episode; `min_success_rate` is over all of them.

use pirate_sim::scenario::{Expectation, Scenario};

use crate::eval::{evaluate, par_map, EpisodeResult, EvalReport};

/// Episodes run for an expectation that does not say how many.
pub const DEFAULT_EPISODES: u32 = 1;

/// Every way `report` falls short of `exp`, each as `scenario / agent / figure: got X, want Y`.
pub fn check(exp: &Expectation, report: &EvalReport) -> Vec<String> {
    let mut failures = Vec::new();
    let mut fail = |figure: &str, got: String, want: String| {
        failures.push(format!(
            "{} / {} / {figure}: got {got}, want {want}",
            report.scenario, exp.agent
        ));
    };
    if let Some(want) = exp.success {
        if let Some(e) = report.episodes.iter().find(|e| e.success != want) {
            fail(
                "success",
                format!("{} (seed {}, {})", e.success, e.seed, e.reason_text()),
                want.to_string(),
            );
        }
    }
    let by_distance =
        |a: &&EpisodeResult, b: &&EpisodeResult| a.distance_m.total_cmp(&b.distance_m);
    if let (Some(want), Some(e)) = (
        exp.min_distance_m,
        report.episodes.iter().min_by(by_distance),
    ) {
        if below(e.distance_m, want) {
            fail(
                "min_distance_m",
                format!(
                    "{:.3} m (seed {}, {})",
                    e.distance_m,
                    e.seed,
                    e.reason_text()
                ),
                format!(">= {want} m"),
            );
        }
    }
    if let (Some(want), Some(e)) = (
        exp.max_distance_m,
        report.episodes.iter().max_by(by_distance),
    ) {
        if below(want, e.distance_m) {
            fail(
                "max_distance_m",
                format!(
                    "{:.3} m (seed {}, {})",
                    e.distance_m,
                    e.seed,
                    e.reason_text()
                ),
                format!("<= {want} m"),
            );
        }
    }
    if let Some(want) = exp.min_success_rate {
        if below(report.success_rate, want) {
            fail(
                "min_success_rate",
                format!(
                    "{:.3} over {} episodes",
                    report.success_rate,
                    report.episodes.len()
                ),
                format!(">= {want}"),
            );
        }
    }
    failures
}

/// Whether `x` fails to reach `min` (NaN never reaches anything).
fn below(x: f32, min: f32) -> bool {
    x.is_nan() || min.is_nan() || x < min
}

/// Runs one `[[expect]]` entry of `scenario` (its evaluation seeds, [`Expectation::seeds`])
/// on `threads` threads and returns its failures; an agent that cannot be evaluated is a
/// failure too.
pub fn check_expectation(scenario: &Scenario, exp: &Expectation, threads: usize) -> Vec<String> {
    let episodes = exp.episodes.unwrap_or(DEFAULT_EPISODES);
    let first = exp.seeds().start;
    match evaluate(scenario, &exp.agent, episodes, first, threads, |_| {}) {
        Ok(report) => check(exp, &report),
        Err(e) => vec![format!(
            "{} / {} / evaluation: got error \"{e}\", want a report",
            scenario.name, exp.agent
        )],
    }
}

/// Checks every `[[expect]]` entry of every scenario, entries spread over `threads` threads;
/// returns all failures, in scenario and entry order.
pub fn check_all(scenarios: &[Scenario], threads: usize) -> Vec<String> {
    let jobs: Vec<(&Scenario, &Expectation)> = scenarios
        .iter()
        .flat_map(|sc| sc.expect.iter().map(move |exp| (sc, exp)))
        .collect();
    par_map(jobs.len(), threads, |i| {
        check_expectation(jobs[i].0, jobs[i].1, 1)
    })
    .into_iter()
    .flatten()
    .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::outcome::Place;
    use pirate_sim::env::EndReason;

    fn episode(seed: u64, distance_m: f32, success: bool) -> EpisodeResult {
        EpisodeResult {
            seed,
            distance_m,
            success,
            steps: 100,
            sim_s: 5.0,
            reason: if success {
                EndReason::Success
            } else {
                EndReason::StepLimit
            },
            detail: None,
            ended_at: Place {
                segment: 0,
                kind: "straight",
                bend: None,
            },
            activity: None,
            bends: Vec::new(),
        }
    }

    fn expectation() -> Expectation {
        Expectation {
            agent: "fake".to_string(),
            success: None,
            min_distance_m: None,
            max_distance_m: None,
            min_success_rate: None,
            episodes: None,
            first_seed: None,
        }
    }

    #[test]
    fn every_failed_figure_is_reported_and_met_ones_are_not() {
        let report = EvalReport::new(
            "fake",
            "pipe",
            vec![episode(0, 1.5, true), episode(1, 0.4, false)],
        );
        let exp = Expectation {
            success: Some(true),
            min_distance_m: Some(1.0),
            max_distance_m: Some(1.2),
            min_success_rate: Some(0.75),
            ..expectation()
        };
        let failures = check(&exp, &report);
        assert_eq!(
            failures,
            vec![
                "pipe / fake / success: got false (seed 1, step_limit), want true",
                "pipe / fake / min_distance_m: got 0.400 m (seed 1, step_limit), want >= 1 m",
                "pipe / fake / max_distance_m: got 1.500 m (seed 0, success), want <= 1.2 m",
                "pipe / fake / min_success_rate: got 0.500 over 2 episodes, want >= 0.75",
            ]
        );
        let met = Expectation {
            min_distance_m: Some(0.3),
            max_distance_m: Some(1.6),
            min_success_rate: Some(0.5),
            ..expectation()
        };
        assert!(check(&met, &report).is_empty());
    }

    #[test]
    fn an_unknown_agent_is_a_failure() {
        let mut sc = pirate_sim::scenario::find("straight-2m").unwrap();
        sc.expect = vec![Expectation {
            agent: "no-such-agent".to_string(),
            success: Some(true),
            ..expectation()
        }];
        let failures = check_all(&[sc], 2);
        assert_eq!(failures.len(), 1, "{failures:?}");
        assert!(
            failures[0].starts_with("straight-2m / no-such-agent / evaluation: got error"),
            "{failures:?}"
        );
        assert!(failures[0].contains("unknown agent"), "{failures:?}");
    }
}
