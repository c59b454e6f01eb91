//! Learning-curve plots like the paper's figures: for each labelled group of runs (one run
//! per seed), the mean of a `curve.csv` column over the seeds against environment steps,
//! with a ±1 std band, drawn to a PNG with plotters; optionally each run smoothed first by a
//! trailing mean over updates.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::prelude::*;
use plotters::style::FontStyle;

use super::curve::{self, CURVE_FILE};
use super::error::{Fallible, FontError, LearnError};

/// Where the plot's font is looked for (Debian `fonts-dejavu-core`).
pub const FONT_PATHS: [&str; 2] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
];

/// Registers the DejaVu font with plotters, once per process.
fn register_font() -> Result<(), FontError> {
    static DONE: OnceLock<Result<(), FontError>> = OnceLock::new();
    *DONE.get_or_init(|| {
        let bytes = FONT_PATHS
            .iter()
            .find_map(|p| std::fs::read(p).ok())
            .ok_or(FontError::Missing)?;
        let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
            .map_err(|_| FontError::Unreadable)
    })
}

/// Mean and std over runs, update by update, as far as the shortest run goes.
pub fn mean_std(runs: &[Vec<(f64, f64)>]) -> Vec<(f64, f64, f64)> {
    let n = runs.iter().map(Vec::len).min().unwrap_or(0);
    (0..n)
        .map(|i| {
            let k = runs.len() as f64;
            let x = runs.iter().map(|r| r[i].0).sum::<f64>() / k;
            let m = runs.iter().map(|r| r[i].1).sum::<f64>() / k;
            let var = runs.iter().map(|r| (r[i].1 - m).powi(2)).sum::<f64>() / k;
            (x, m, var.sqrt())
        })
        .collect()
}

/// Each point's value replaced by the mean of the last `window` values up to it (fewer at the
/// start); a window of 0 or 1 leaves the run as it is.
pub fn trailing_mean(run: &[(f64, f64)], window: usize) -> Vec<(f64, f64)> {
    let window = window.max(1);
    let mut sum = 0.0;
    run.iter()
        .enumerate()
        .map(|(i, &(x, y))| {
            sum += y;
            if i >= window {
                sum -= run[i - window].1;
            }
            (x, sum / (i + 1).min(window) as f64)
        })
        .collect()
}

/// A labelled group of runs (one per seed).
pub struct Group {
    /// Legend label.
    pub label: String,
    /// Runs: each a run directory holding a `curve.csv`, or a curve file itself (such as the
    /// copies under `docs/results/curves/`).
    pub runs: Vec<PathBuf>,
}

/// The curve file of `run`: `run` itself when it names a `.csv` file, else its `curve.csv`.
fn curve_file(run: &Path) -> PathBuf {
    if run.extension().is_some_and(|e| e == "csv") {
        run.to_path_buf()
    } else {
        run.join(CURVE_FILE)
    }
}

/// Draws `column` of every group (mean ± std over its runs, each run first smoothed by a
/// trailing mean over `smooth` updates) against steps into `out`.
pub fn plot(
    groups: &[Group],
    column: &str,
    title: &str,
    smooth: usize,
    out: &Path,
) -> Fallible<()> {
    register_font()?;
    let mut series = Vec::new();
    for g in groups {
        let runs = g
            .runs
            .iter()
            .map(|r| curve::read_column(&curve_file(r), column).map(|c| trailing_mean(&c, smooth)))
            .collect::<Fallible<Vec<_>>>()?;
        series.push((g.label.clone(), mean_std(&runs)));
    }
    let points = series.iter().flat_map(|(_, s)| s.iter());
    let (mut x_max, mut y_min, mut y_max) = (1.0f64, f64::INFINITY, f64::NEG_INFINITY);
    for (x, m, s) in points {
        x_max = x_max.max(*x);
        y_min = y_min.min(m - s);
        y_max = y_max.max(m + s);
    }
    if !y_min.is_finite() {
        return Err(LearnError::NothingToPlot {
            column: column.to_string(),
        });
    }
    if y_max - y_min < 1e-6 {
        y_max += 0.5;
        y_min -= 0.5;
    }
    let draw = || -> Result<(), Box<dyn std::error::Error>> {
        let root = BitMapBackend::new(out, (900, 560)).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(16)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(0.0..x_max, y_min..y_max)?;
        chart
            .configure_mesh()
            .x_desc("environment steps")
            .y_desc(column.replace('_', " "))
            .draw()?;
        for (k, (label, s)) in series.iter().enumerate() {
            let colour = Palette99::pick(k).to_rgba();
            let mut band: Vec<(f64, f64)> = s.iter().map(|(x, m, sd)| (*x, m + sd)).collect();
            band.extend(s.iter().rev().map(|(x, m, sd)| (*x, m - sd)));
            chart.draw_series(std::iter::once(Polygon::new(
                band,
                colour.mix(0.2).filled(),
            )))?;
            chart
                .draw_series(LineSeries::new(
                    s.iter().map(|(x, m, _)| (*x, *m)),
                    colour.stroke_width(2),
                ))?
                .label(label.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()?;
        root.present()?;
        Ok(())
    };
    draw().map_err(|e| LearnError::Draw {
        path: out.to_path_buf(),
        message: e.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_and_std_over_seeds() {
        let a = vec![(10.0, 1.0), (20.0, 3.0), (30.0, 9.0)];
        let b = vec![(10.0, 3.0), (20.0, 5.0)];
        let s = mean_std(&[a, b]);
        assert_eq!(s, vec![(10.0, 2.0, 1.0), (20.0, 4.0, 1.0)]);
    }

    #[test]
    fn a_trailing_mean_averages_the_last_updates_and_keeps_the_steps() {
        let run = vec![(1.0, 0.0), (2.0, 2.0), (3.0, 4.0), (4.0, 10.0)];
        assert_eq!(
            trailing_mean(&run, 2),
            vec![(1.0, 0.0), (2.0, 1.0), (3.0, 3.0), (4.0, 7.0)]
        );
        assert_eq!(trailing_mean(&run, 0), run);
        assert_eq!(trailing_mean(&run, 1), run);
    }

    #[test]
    fn a_run_is_a_directory_or_a_curve_file() {
        assert_eq!(
            curve_file(Path::new("runs/a/seed-1")),
            Path::new("runs/a/seed-1").join(CURVE_FILE)
        );
        let copy = Path::new("docs/results/curves/a-seed-1.csv");
        assert_eq!(curve_file(copy), copy);
    }
}
