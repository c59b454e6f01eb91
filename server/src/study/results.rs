//! The study's results: per scenario, how each controller did over its trials, and the CSV
//! export of that table.

use crate::protocol::Controller;
use serde::{Deserialize, Serialize};

/// How one controller did on one scenario, over every trial recorded for the pair.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct ControllerResults {
    /// Who drove: a human, an agent, or a human master over an agent's skills.
    pub controller: Controller,
    /// Trials recorded.
    pub trials: u32,
    /// Trials that reached the goal.
    pub successes: u32,
    /// `successes / trials`, from 0 to 1.
    pub success_rate: f64,
    /// The longest distance travelled in one trial, in metres.
    pub best_distance_m: f64,
    /// The mean distance travelled, in metres.
    pub mean_distance_m: f64,
    /// The mean simulated time of a trial, in seconds.
    pub mean_sim_s: f64,
}

/// The results on one scenario: its controllers, best first (highest success rate, then
/// longest mean distance, then by name).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct ScenarioResults {
    /// The scenario's name.
    pub scenario: String,
    /// Each controller that has trials on the scenario, best first.
    pub controllers: Vec<ControllerResults>,
}

/// The header line of [`results_csv`].
pub const RESULTS_CSV_HEADER: &str =
    "scenario,controller_kind,controller,trials,successes,success_rate,best_distance_m,mean_distance_m,mean_sim_s";

/// The results as CSV (RFC 4180): the [`RESULTS_CSV_HEADER`] line, then one row per scenario
/// and controller in the order given; lines end with CRLF, fields holding a comma, a quote or
/// a line break are quoted, and the real numbers have three decimals.
pub fn results_csv(results: &[ScenarioResults]) -> String {
    let rows = results.iter().flat_map(|scenario| {
        scenario.controllers.iter().map(|c| {
            vec![
                scenario.scenario.clone(),
                c.controller.kind().as_str().to_owned(),
                c.controller.name().to_owned(),
                c.trials.to_string(),
                c.successes.to_string(),
                decimal3(c.success_rate),
                decimal3(c.best_distance_m),
                decimal3(c.mean_distance_m),
                decimal3(c.mean_sim_s),
            ]
        })
    });
    csv_text(RESULTS_CSV_HEADER, rows)
}

/// CSV text (RFC 4180, CRLF line ends, fields quoted when they need it): the `header` line
/// (comma-separated names), then `rows`.
pub(crate) fn csv_text(header: &str, rows: impl IntoIterator<Item = Vec<String>>) -> String {
    let mut out = csv::WriterBuilder::new()
        .terminator(csv::Terminator::CRLF)
        .from_writer(Vec::new());
    // Writing into memory cannot fail, and every field is UTF-8.
    out.write_record(header.split(','))
        .expect("CSV into memory");
    for row in rows {
        out.write_record(row).expect("CSV into memory");
    }
    let bytes = out.into_inner().expect("CSV into memory");
    String::from_utf8(bytes).expect("CSV of UTF-8 fields")
}

/// A real number with three decimals; negative zero is written as `0.000`.
pub(crate) fn decimal3(x: f64) -> String {
    // Adding positive zero turns -0.0 into 0.0 and leaves every other value unchanged.
    format!("{:.3}", x + 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn controller(
        name: &str,
        trials: u32,
        successes: u32,
        best: f64,
        mean: f64,
        sim: f64,
    ) -> ControllerResults {
        ControllerResults {
            controller: Controller::from_request(name, false),
            trials,
            successes,
            success_rate: f64::from(successes) / f64::from(trials),
            best_distance_m: best,
            mean_distance_m: mean,
            mean_sim_s: sim,
        }
    }

    #[test]
    fn csv_has_the_header_and_one_row_per_controller() {
        let results = vec![
            ScenarioResults {
                scenario: "eval-5-junction".to_owned(),
                controllers: vec![
                    controller("scripted", 3, 2, 12.5, 10.0, 41.25),
                    controller("human, alice", 3, 1, 9.0, 6.0 + 1.0 / 3.0, 50.0),
                ],
            },
            ScenarioResults {
                scenario: "straight \"short\"".to_owned(),
                controllers: vec![controller("naive-drive", 1, 0, 0.0, -0.0, 2.0)],
            },
        ];
        let expected = "scenario,controller_kind,controller,trials,successes,success_rate,best_distance_m,mean_distance_m,mean_sim_s\r\n\
            eval-5-junction,agent,scripted,3,2,0.667,12.500,10.000,41.250\r\n\
            eval-5-junction,agent,\"human, alice\",3,1,0.333,9.000,6.333,50.000\r\n\
            \"straight \"\"short\"\"\",agent,naive-drive,1,0,0.000,0.000,0.000,2.000\r\n";
        assert_eq!(results_csv(&results), expected);
    }

    #[test]
    fn csv_of_no_results_is_the_header_alone() {
        assert_eq!(results_csv(&[]), format!("{RESULTS_CSV_HEADER}\r\n"));
    }

    #[test]
    fn names_with_commas_quotes_and_line_breaks_round_trip() {
        let names = [
            "a\nb",
            "a\rb",
            "say \"hi\", twice",
            "plain-name_1",
            " padded ",
        ];
        let results = vec![ScenarioResults {
            scenario: "pipe, \"long\"\r\nversion".to_owned(),
            controllers: names
                .iter()
                .map(|n| controller(n, 2, 1, 1.0, 0.5, 3.0))
                .collect(),
        }];
        let text = results_csv(&results);
        let mut reader = csv::Reader::from_reader(text.as_bytes());
        let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
        assert_eq!(header.join(","), RESULTS_CSV_HEADER);
        let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
        assert_eq!(rows.len(), names.len());
        for (row, name) in rows.iter().zip(names) {
            assert_eq!(&row[0], "pipe, \"long\"\r\nversion");
            assert_eq!(&row[1], "agent");
            assert_eq!(&row[2], name);
            assert_eq!(&row[5], "0.500");
        }
        assert!(
            text.contains(",plain-name_1,"),
            "unquoted when plain: {text}"
        );
    }
}
