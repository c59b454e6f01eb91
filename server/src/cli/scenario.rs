//! `pirate scenario`: list the bundled scenarios and show one network.

use anyhow::Context;
use clap::Subcommand;
use pirate_sim::pipe::{direction_name, PipeNetwork, SegmentShape};
use pirate_sim::scenario::{self, Scenario};
use serde_json::{json, Value};

/// Scenario subcommands.
#[derive(Subcommand, Debug)]
pub enum ScenarioCommand {
    /// List the bundled scenarios: name, kind, network summary and description.
    List,
    /// Show one scenario's network: every segment, the total length, end point and start.
    Show {
        /// A bundled scenario's name, or a path to a `.toml` file.
        scenario: String,
        /// Episode seed (dynamic scenarios draw a different network per seed).
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
}

/// Runs a scenario subcommand.
pub fn run(cmd: ScenarioCommand) -> anyhow::Result<()> {
    match cmd {
        ScenarioCommand::List => {
            super::output::emit(&list_table(&scenario::bundled()))?;
            Ok(())
        }
        ScenarioCommand::Show {
            scenario: which,
            seed,
            json,
        } => {
            let sc = scenario::find(&which).with_context(|| format!("cannot show `{which}`"))?;
            let text = if json {
                format!("{}\n", serde_json::to_string_pretty(&show_json(&sc, seed))?)
            } else {
                show_text(&sc, seed)
            };
            super::output::emit(&text)?;
            Ok(())
        }
    }
}

/// Formats rows as left-aligned columns separated by two spaces.
fn table(rows: &[Vec<String>]) -> String {
    let cols = rows.iter().map(Vec::len).max().unwrap_or(0);
    let widths: Vec<usize> = (0..cols)
        .map(|c| {
            rows.iter()
                .filter_map(|r| r.get(c))
                .map(|s| s.chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    let mut out = String::new();
    for row in rows {
        let mut line = String::new();
        for (c, cell) in row.iter().enumerate() {
            if c + 1 == row.len() {
                line.push_str(cell);
            } else {
                let pad = widths[c] - cell.chars().count();
                line.push_str(cell);
                line.push_str(&" ".repeat(pad + 2));
            }
        }
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out
}

/// The `scenario list` table.
fn list_table(all: &[Scenario]) -> String {
    let mut rows = vec![vec![
        "NAME".to_string(),
        "KIND".to_string(),
        "NETWORK".to_string(),
        "DESCRIPTION".to_string(),
    ]];
    for sc in all {
        rows.push(vec![
            sc.name.clone(),
            sc.kind_name().to_string(),
            sc.summary(),
            sc.description.clone(),
        ]);
    }
    table(&rows)
}

fn fmt_vec(v: [f32; 3]) -> String {
    format!("({:.3}, {:.3}, {:.3})", v[0], v[1], v[2])
}

/// The `scenario show` text.
fn show_text(sc: &Scenario, seed: u64) -> String {
    let net = sc.network(seed);
    let mut out = format!("{} ({}): {}\n", sc.name, sc.kind_name(), sc.description);
    out.push_str(&format!("source:        {}\n", sc.source));
    if sc.is_dynamic() {
        out.push_str(&format!("seed:          {seed}\n"));
        out.push_str(&format!("generator:     {}\n", sc.summary()));
    }
    out.push_str(&format!("diameter:      {:.0} mm\n", net.diameter * 1000.0));
    out.push_str(&format!("max steps:     {}\n\n", sc.episode.max_steps));
    let mut rows = vec![[
        "#",
        "TYPE",
        "START [m]",
        "LENGTH [m]",
        "RADIUS",
        "DIRECTION",
    ]
    .map(String::from)
    .to_vec()];
    for (i, seg) in net.segments().iter().enumerate() {
        let (kind, radius, dir) = match seg.shape {
            SegmentShape::Straight { .. } => ("straight", String::new(), String::new()),
            SegmentShape::Bend { radius } => (
                "bend",
                format!("{:.1}D = {:.3} m", radius / net.diameter, radius),
                seg.direction_deg.map(direction_name).unwrap_or_default(),
            ),
        };
        rows.push(vec![
            i.to_string(),
            kind.to_string(),
            format!("{:.3}", seg.s_start),
            format!("{:.3}", seg.length()),
            radius,
            dir,
        ]);
    }
    out.push_str(&table(&rows));
    let end = net.end_point();
    out.push_str(&format!(
        "\ntotal length:  {:.3} m ({} bends)\n",
        net.length(),
        net.bends().count()
    ));
    out.push_str(&format!("end point:     {} m\n", fmt_vec(end.to_array())));
    out.push_str(&format!(
        "start:         s = {:.3} m, roll {}°\n",
        sc.start_arclength(&net, seed),
        sc.start.roll_deg
    ));
    out
}

/// An `f32` as an `f64` rounded to micrometres, so JSON shows `0.1`, not `0.10000000149`.
fn r(x: f32) -> f64 {
    (f64::from(x) * 1e6).round() / 1e6
}

/// The `scenario show --json` document.
fn show_json(sc: &Scenario, seed: u64) -> Value {
    let net: PipeNetwork = sc.network(seed);
    let segments: Vec<Value> = net
        .segments()
        .iter()
        .map(|seg| match seg.shape {
            SegmentShape::Straight { .. } => json!({
                "type": "straight",
                "s_start_m": r(seg.s_start),
                "length_m": r(seg.length()),
            }),
            SegmentShape::Bend { radius } => json!({
                "type": "bend",
                "s_start_m": r(seg.s_start),
                "length_m": r(seg.length()),
                "radius_d": r(radius / net.diameter),
                "radius_m": r(radius),
                "direction_deg": seg.direction_deg,
                "direction": seg.direction_deg.map(direction_name),
            }),
        })
        .collect();
    json!({
        "name": sc.name,
        "description": sc.description,
        "kind": sc.kind_name(),
        "summary": sc.summary(),
        "source": sc.source,
        "seed": seed,
        "diameter_m": r(net.diameter),
        "max_steps": sc.episode.max_steps,
        "segments": segments,
        "total_length_m": r(net.length()),
        "bends": net.bends().count(),
        "end_point_m": net.end_point().to_array().map(r),
        "start_arclength_m": r(sc.start_arclength(&net, seed)),
        "start_roll_deg": sc.start.roll_deg,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn list_has_every_bundled_scenario_in_aligned_columns() {
        let all = scenario::bundled();
        let text = list_table(&all);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), all.len() + 1);
        let col = lines[0].find("KIND").unwrap();
        for (line, sc) in lines[1..].iter().zip(&all) {
            assert!(line.starts_with(&sc.name));
            assert_eq!(
                &line[col..col + sc.kind_name().len()],
                sc.kind_name(),
                "{line}"
            );
        }
    }

    #[test]
    fn show_eval_5_junction_prints_its_total() {
        let sc = scenario::find("eval-5-junction").unwrap();
        let text = show_text(&sc, 0);
        let total: f32 = text
            .lines()
            .find_map(|l| l.strip_prefix("total length:"))
            .and_then(|l| l.split_whitespace().next())
            .and_then(|v| v.parse().ok())
            .expect("total length line");
        assert!((6.4..=6.8).contains(&total), "{text}");
        assert!(text.contains("1.0D = 0.100 m") && text.contains("up") && text.contains("left"));
        let j = show_json(&sc, 0);
        assert_eq!(j["segments"].as_array().unwrap().len(), 11);
        assert_eq!(j["bends"], 5);
        assert_eq!(j["diameter_m"], 0.1);
        assert_eq!(
            j["total_length_m"].as_f64().map(|t| (t * 1e3).round()),
            Some(6600.0)
        );
    }

    #[test]
    fn show_dynamic_depends_on_the_seed() {
        let sc = scenario::find("dynamic-3-junction").unwrap();
        assert_eq!(show_json(&sc, 3), show_json(&sc, 3));
        assert_ne!(show_json(&sc, 3)["segments"], show_json(&sc, 4)["segments"]);
    }
}
