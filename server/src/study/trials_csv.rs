//! The per-trial CSV export: one row per recorded trial, every field of [`Trial`].

use super::results::{csv_text, decimal3};
use super::trial::Trial;

/// The header line of [`trials_csv`]: a trial's fields, the controller as its kind and name.
pub const TRIALS_CSV_HEADER: &str = "id,session_id,operator,scenario,seed,controller_kind,controller,mode,distance_m,success,steps,sim_s,wall_s,inputs,end_reason,end_detail,started_at_ms,ended_at_ms";

/// The trials as CSV (RFC 4180, CRLF line ends): the [`TRIALS_CSV_HEADER`] line, then one
/// row per trial in the order given. `success` is `true` or `false`, `end_detail` empty when
/// there is none, distances and times have three decimals.
pub fn trials_csv(trials: &[Trial]) -> String {
    let rows = trials.iter().map(|t| {
        let d = &t.data;
        vec![
            t.id.to_string(),
            d.session_id.clone(),
            d.operator.clone(),
            d.scenario.clone(),
            d.seed.to_string(),
            d.controller.kind().as_str().to_owned(),
            d.controller.name().to_owned(),
            d.mode.as_str().to_owned(),
            decimal3(d.distance_m),
            d.success.to_string(),
            d.steps.to_string(),
            decimal3(d.sim_s),
            decimal3(d.wall_s),
            d.inputs.to_string(),
            d.end_reason.as_str().to_owned(),
            d.end_detail.clone().unwrap_or_default(),
            d.started_at_ms.to_string(),
            d.ended_at_ms.to_string(),
        ]
    });
    csv_text(TRIALS_CSV_HEADER, rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::trial::tests::sample;
    use crate::study::NewTrial;
    use pirate_sim::env::EndReason;

    #[test]
    fn one_row_per_trial_with_every_field() {
        let trials = vec![
            Trial {
                id: 3,
                data: sample(),
            },
            Trial {
                id: 4,
                data: NewTrial {
                    operator: "bob, \"B\"".to_owned(),
                    end_reason: EndReason::Aborted,
                    end_detail: Some("a, b".to_owned()),
                    ..sample()
                },
            },
        ];
        let text = trials_csv(&trials);
        let mut reader = csv::Reader::from_reader(text.as_bytes());
        let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
        assert_eq!(header.join(","), TRIALS_CSV_HEADER);
        let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
        assert_eq!(rows.len(), 2);
        let field = |row: &csv::StringRecord, name: &str| {
            row[header.iter().position(|h| h == name).unwrap()].to_owned()
        };
        assert_eq!(field(&rows[0], "id"), "3");
        assert_eq!(field(&rows[0], "controller_kind"), "human");
        assert_eq!(field(&rows[0], "mode"), "study");
        assert_eq!(field(&rows[0], "distance_m"), "3.250");
        assert_eq!(field(&rows[0], "end_reason"), "step_limit");
        assert_eq!(field(&rows[0], "end_detail"), "");
        assert_eq!(field(&rows[0], "inputs"), "57");
        assert_eq!(field(&rows[1], "operator"), "bob, \"B\"");
        assert_eq!(field(&rows[1], "end_reason"), "aborted");
        assert_eq!(field(&rows[1], "end_detail"), "a, b");
    }

    #[test]
    fn no_trials_is_the_header_alone() {
        assert_eq!(trials_csv(&[]), format!("{TRIALS_CSV_HEADER}\r\n"));
    }
}
