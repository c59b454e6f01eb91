//! Turns a parsed [`ScenarioFile`] into a validated [`Scenario`], naming the offending field
//! of every problem.

use super::error::{ScenarioError, StartError};
use super::generator::{self, find_self_overlap};
use super::schema::{GeneratorSpec, RangeSpec, ScenarioFile, SegmentEntry, SegmentKind, StartSpec};
use super::{Scenario, ScenarioKind, DEFAULT_START_S, ROBOT_LENGTH_M};
use crate::pipe::SegmentSpec;
use rapier3d::math::Real;
use std::f32::consts::FRAC_PI_2;

/// Supported inner diameters (mm).
const DIAMETER_MM: (Real, Real) = (80.0, 125.0);
/// Supported bend radii (multiples of D).
const RADIUS_D: (Real, Real) = (1.0, 4.0);
/// Longest straight accepted (m).
const MAX_STRAIGHT_M: Real = 100.0;
/// Most bends a generator may draw.
const MAX_BENDS: u32 = 20;
/// Seeds a dynamic scenario must be able to draw at load time.
const CHECKED_SEEDS: u64 = 4;

type Res<T> = Result<T, ScenarioError>;

/// Parses and validates a scenario file's text.
pub(crate) fn parse(file: &str, text: &str) -> Res<Scenario> {
    let raw: ScenarioFile =
        toml::from_str(text).map_err(|e| ScenarioError::from_toml(file, text, &e))?;
    let err = |field: &str, msg: String| ScenarioError::field(file, field, msg);

    if raw.name.is_empty()
        || !raw
            .name
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-' || c == '_')
    {
        return Err(err(
            "name",
            format!(
                "`{}` must be non-empty and use only lowercase letters, digits, '-' and '_'",
                raw.name
            ),
        ));
    }
    if raw.description.trim().is_empty() || raw.description.contains('\n') {
        return Err(err("description", "must be one non-empty line".into()));
    }
    in_range(file, "diameter_mm", raw.diameter_mm, DIAMETER_MM)?;

    let kind = match (raw.segments, raw.generator) {
        (Some(_), Some(_)) => {
            return Err(err(
                "generator",
                "give either [[segments]] (static) or [generator] (dynamic), not both".into(),
            ))
        }
        (None, None) => {
            return Err(err(
                "segments",
                "is required: give [[segments]] (static) or [generator] (dynamic)".into(),
            ))
        }
        (Some(entries), None) => ScenarioKind::Static {
            segments: segments(file, &entries)?,
        },
        (None, Some(g)) => {
            check_generator(file, &g)?;
            ScenarioKind::Dynamic(g)
        }
    };

    if raw.episode.max_steps == 0 {
        return Err(err("episode.max_steps", "must be at least 1".into()));
    }
    check_start_fields(file, &raw.start)?;
    for (i, e) in raw.expect.iter().enumerate() {
        let f = |k: &str| format!("expect[{i}].{k}");
        if e.agent.trim().is_empty() {
            return Err(err(&f("agent"), "must not be empty".into()));
        }
        if let Some(d) = e.min_distance_m {
            if !(d.is_finite() && d >= 0.0) {
                return Err(err(&f("min_distance_m"), format!("{d} must be >= 0")));
            }
        }
        if let Some(d) = e.max_distance_m {
            if !(d.is_finite() && d >= e.min_distance_m.unwrap_or(0.0)) {
                return Err(err(
                    &f("max_distance_m"),
                    format!("{d} must be >= 0 and >= min_distance_m"),
                ));
            }
        }
        if let Some(r) = e.min_success_rate {
            in_range(file, &f("min_success_rate"), r, (0.0, 1.0))?;
        }
        if e.episodes == Some(0) {
            return Err(err(&f("episodes"), "must be at least 1".into()));
        }
        let (seeds, eval) = (e.seeds(), super::seeds::EVALUATION);
        if seeds.start < eval.start || seeds.end > eval.end {
            return Err(err(
                &f("first_seed"),
                format!(
                    "runs seeds {}..{}, which must be evaluation seeds ({}..{}): those below \
                     are for development, those above for training",
                    seeds.start, seeds.end, eval.start, eval.end
                ),
            ));
        }
    }

    let scenario = Scenario {
        source: file.to_string(),
        name: raw.name,
        description: raw.description,
        diameter_mm: raw.diameter_mm,
        kind,
        episode: raw.episode,
        start: raw.start,
        expect: raw.expect,
    };
    match &scenario.kind {
        ScenarioKind::Static { .. } => {
            let net = scenario.network(0);
            net.validate().map_err(|e| err("segments", e.to_string()))?;
            if let Some((a, b)) = find_self_overlap(&net) {
                return Err(err(
                    "segments",
                    format!(
                        "the pipe overlaps itself: segments {a} and {b} come closer than {:.3} m",
                        generator::overlap_clearance(net.diameter)
                    ),
                ));
            }
            scenario
                .check_start(&net)
                .map_err(|e| err(start_field(&scenario.start, &e), e.to_string()))?;
        }
        ScenarioKind::Dynamic(g) => {
            check_dynamic_start(file, g, scenario.diameter_mm, &scenario.start)?;
            for seed in 0..CHECKED_SEEDS {
                generator::generate(g, scenario.diameter_mm, seed)
                    .map_err(|e| err("generator", e.to_string()))?;
            }
        }
    }
    Ok(scenario)
}

/// The start field to blame for a start problem.
fn start_field(start: &StartSpec, problem: &StartError) -> &'static str {
    if matches!(problem, StartError::NoSuchBend { .. }) {
        "start.bend"
    } else if start.offset_m.is_some() {
        "start.offset_m"
    } else {
        "start"
    }
}

fn in_range(file: &str, field: &str, v: Real, (lo, hi): (Real, Real)) -> Res<()> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(ScenarioError::field(
            file,
            field,
            format!("{v} must be between {lo} and {hi}"),
        ))
    }
}

/// Converts and checks the `[[segments]]` list.
fn segments(file: &str, entries: &[SegmentEntry]) -> Res<Vec<SegmentSpec>> {
    let err = |field: String, msg: &str| ScenarioError::field(file, field, msg);
    if entries.is_empty() {
        return Err(err(
            "segments".into(),
            "the list is empty; a network needs at least one straight",
        ));
    }
    let mut specs = Vec::with_capacity(entries.len());
    for (i, e) in entries.iter().enumerate() {
        let f = |k: &str| format!("segments[{i}].{k}");
        let spec = match e.kind {
            SegmentKind::Straight => {
                for (name, given) in [
                    ("radius_d", e.radius_d.is_some()),
                    ("direction", e.direction.is_some()),
                    ("direction_deg", e.direction_deg.is_some()),
                ] {
                    if given {
                        return Err(err(f(name), "is not allowed on a straight"));
                    }
                }
                let Some(length) = e.length else {
                    return Err(err(f("length"), "is required for a straight"));
                };
                if !(length.is_finite() && length > 0.0 && length <= MAX_STRAIGHT_M) {
                    return Err(ScenarioError::field(
                        file,
                        f("length"),
                        format!("{length} must be > 0 and at most {MAX_STRAIGHT_M} m"),
                    ));
                }
                SegmentSpec::Straight { length }
            }
            SegmentKind::Bend => {
                if e.length.is_some() {
                    return Err(err(
                        f("length"),
                        "is not allowed on a bend (its length follows from radius_d)",
                    ));
                }
                let Some(radius_d) = e.radius_d else {
                    return Err(err(f("radius_d"), "is required for a bend"));
                };
                in_range(file, &f("radius_d"), radius_d, RADIUS_D)?;
                let direction_deg = match (e.direction, e.direction_deg) {
                    (Some(_), Some(_)) => {
                        return Err(err(
                            f("direction_deg"),
                            "give either direction or direction_deg, not both",
                        ))
                    }
                    (None, None) => {
                        return Err(err(f("direction"), "is required for a bend"));
                    }
                    (Some(d), None) => d.deg(),
                    (None, Some(d)) => d,
                };
                if !direction_deg.is_finite() {
                    return Err(err(
                        f("direction_deg"),
                        "must be a finite number of degrees",
                    ));
                }
                SegmentSpec::Bend {
                    radius_d,
                    direction_deg,
                }
            }
        };
        specs.push(spec);
    }
    let last = specs.len() - 1;
    for (i, which) in [(0, "first"), (last, "last")] {
        if matches!(specs[i], SegmentSpec::Bend { .. }) {
            return Err(ScenarioError::field(
                file,
                format!("segments[{i}].type"),
                format!("the {which} segment must be a straight, not a bend"),
            ));
        }
    }
    Ok(specs)
}

fn check_length_range(file: &str, field: &str, r: RangeSpec<Real>) -> Res<()> {
    let err = |msg: String| ScenarioError::field(file, field, msg);
    if !(r.min.is_finite() && r.max.is_finite()) {
        return Err(err("must be finite".into()));
    }
    if r.min <= 0.0 {
        return Err(err(format!("{r} m: lengths must be positive")));
    }
    if r.min > r.max {
        return Err(err(format!("min {} is greater than max {}", r.min, r.max)));
    }
    if r.max > MAX_STRAIGHT_M {
        return Err(err(format!("{} must be at most {MAX_STRAIGHT_M} m", r.max)));
    }
    Ok(())
}

/// Checks the `[generator]` table's ranges and choice lists.
fn check_generator(file: &str, g: &GeneratorSpec) -> Res<()> {
    let err = |field: &str, msg: String| ScenarioError::field(file, field, msg);
    if g.bends.min > g.bends.max {
        return Err(err(
            "generator.bends",
            format!("min {} is greater than max {}", g.bends.min, g.bends.max),
        ));
    }
    if g.bends.max > MAX_BENDS {
        return Err(err(
            "generator.bends",
            format!("{} must be at most {MAX_BENDS}", g.bends.max),
        ));
    }
    check_length_range(file, "generator.spacing_m", g.spacing_m)?;
    check_length_range(file, "generator.lead_in_m", g.lead_in_m)?;
    check_length_range(file, "generator.lead_out_m", g.lead_out_m)?;
    if g.radii_d.is_empty() {
        return Err(err(
            "generator.radii_d",
            "must list at least one radius".into(),
        ));
    }
    for (i, &r) in g.radii_d.iter().enumerate() {
        in_range(file, &format!("generator.radii_d[{i}]"), r, RADIUS_D)?;
    }
    let lists = std::iter::once(("directions", &g.directions))
        .chain(g.first_directions.iter().map(|f| ("first_directions", f)));
    for (key, directions) in lists {
        if directions.is_empty() && g.bends.max > 0 {
            return Err(err(
                &format!("generator.{key}"),
                "must list at least one direction".into(),
            ));
        }
        for (i, d) in directions.iter().enumerate() {
            if !d.deg().is_finite() {
                return Err(err(
                    &format!("generator.{key}[{i}]"),
                    "must be finite".into(),
                ));
            }
        }
    }
    if let Some(ds) = &g.diameters_mm {
        if ds.is_empty() {
            return Err(err(
                "generator.diameters_mm",
                "must list at least one diameter".into(),
            ));
        }
        for (i, &d) in ds.iter().enumerate() {
            in_range(
                file,
                &format!("generator.diameters_mm[{i}]"),
                d,
                DIAMETER_MM,
            )?;
        }
    }
    Ok(())
}

/// Checks the `[start]` fields on their own.
fn check_start_fields(file: &str, s: &StartSpec) -> Res<()> {
    let f = s.bend_fraction;
    in_range(file, "start.bend_fraction", f.min, (0.0, 1.0))?;
    in_range(file, "start.bend_fraction", f.max, (f.min, 1.0))?;
    if s.bend.is_none() && (f.min != 0.0 || f.max != 0.0) {
        return Err(ScenarioError::field(
            file,
            "start.bend_fraction",
            "needs start.bend (which bend it is a fraction of)",
        ));
    }
    if let Some(o) = s.offset_m {
        if !(o.min.is_finite() && o.max.is_finite()) {
            return Err(ScenarioError::field(
                file,
                "start.offset_m",
                "must be finite",
            ));
        }
        if o.min > o.max {
            return Err(ScenarioError::field(
                file,
                "start.offset_m",
                format!("min {} is greater than max {}", o.min, o.max),
            ));
        }
    }
    if !s.roll_deg.is_finite() {
        return Err(ScenarioError::field(
            file,
            "start.roll_deg",
            "must be finite",
        ));
    }
    Ok(())
}

/// Checks that the start fits every network the generator can draw.
fn check_dynamic_start(file: &str, g: &GeneratorSpec, diameter_mm: Real, s: &StartSpec) -> Res<()> {
    let d_min = match &g.diameters_mm {
        Some(ds) => ds.iter().copied().fold(Real::INFINITY, Real::min),
        None => diameter_mm,
    };
    let r_min = g.radii_d.iter().copied().fold(Real::INFINITY, Real::min);
    let bend_min = r_min * d_min / 1000.0 * FRAC_PI_2;
    let field = if s.offset_m.is_some() {
        "start.offset_m"
    } else {
        "start"
    };
    let err = |field: &str, msg: String| ScenarioError::field(file, field, msg);
    let nb = g.bends.min as usize;
    let [low, high] = s.extremes();
    let (earliest, room_after) = match s.bend {
        None => {
            let start = low.offset_m.unwrap_or(DEFAULT_START_S);
            let latest = high.offset_m.unwrap_or(DEFAULT_START_S);
            let mut shortest = g.lead_in_m.min + g.lead_out_m.min;
            if nb > 0 {
                shortest += nb as Real * bend_min + (nb - 1) as Real * g.spacing_m.min;
            }
            (start, shortest - latest)
        }
        Some(k) => {
            if k >= nb {
                return Err(err(
                    "start.bend",
                    format!(
                        "bend {k} is not in every network: the generator may draw only {nb} bend(s)"
                    ),
                ));
            }
            let earliest = g.lead_in_m.min
                + k as Real * (g.spacing_m.min + bend_min)
                + low.bend_fraction * bend_min
                + low.offset_m.unwrap_or(0.0);
            // From the bend's entry there is at least the bend and the lead-out left.
            let room = (1.0 - high.bend_fraction) * bend_min + g.lead_out_m.min
                - high.offset_m.unwrap_or(0.0);
            (earliest, room)
        }
    };
    if earliest < ROBOT_LENGTH_M - 1e-5 {
        return Err(err(
            field,
            format!(
                "the front module may start at {earliest:.3} m, but the {ROBOT_LENGTH_M} m robot \
                 needs at least {ROBOT_LENGTH_M} m of pipe behind it"
            ),
        ));
    }
    if room_after < -1e-5 {
        return Err(err(
            field,
            "the start may lie beyond the end of the shortest network the generator draws".into(),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEAD: &str = "name = \"t\"\ndescription = \"test\"\ndiameter_mm = 100\n";

    fn parse_err(body: &str) -> ScenarioError {
        parse("t.toml", &format!("{HEAD}{body}")).unwrap_err()
    }

    #[test]
    fn directions_by_name_or_degrees() {
        let body = r#"
segments = [
  { type = "straight", length = 1.0 },
  { type = "bend", radius_d = 1, direction = "right" },
  { type = "straight", length = 0.5 },
  { type = "bend", radius_d = 2, direction = 45 },
  { type = "straight", length = 0.5 },
  { type = "bend", radius_d = 2, direction_deg = 180 },
  { type = "straight", length = 1.0 },
]
"#;
        let sc = parse("t.toml", &format!("{HEAD}{body}")).unwrap();
        let ScenarioKind::Static { segments } = &sc.kind else {
            panic!("static expected")
        };
        let dirs: Vec<Real> = segments
            .iter()
            .filter_map(|s| match s {
                SegmentSpec::Bend { direction_deg, .. } => Some(*direction_deg),
                SegmentSpec::Straight { .. } => None,
            })
            .collect();
        assert_eq!(dirs, vec![270.0, 45.0, 180.0]);
    }

    #[test]
    fn segment_fields_must_fit_the_type() {
        let cases = [
            (
                "[[segments]]\ntype = \"straight\"\nlength = 1\nradius_d = 1\n",
                "segments[0].radius_d",
            ),
            ("[[segments]]\ntype = \"straight\"\n", "segments[0].length"),
            (
                "[[segments]]\ntype = \"straight\"\nlength = 1\n[[segments]]\ntype = \"bend\"\nradius_d = 1\n",
                "segments[1].direction",
            ),
            (
                "[[segments]]\ntype = \"straight\"\nlength = 1\n[[segments]]\ntype = \"bend\"\nradius_d = 1\ndirection = \"up\"\ndirection_deg = 0\n",
                "segments[1].direction_deg",
            ),
            (
                "[[segments]]\ntype = \"straight\"\nlength = 1\n[[segments]]\ntype = \"bend\"\nlength = 1\n",
                "segments[1].length",
            ),
            ("[[segments]]\ntype = \"elbow\"\n", "segments[0].type"),
            ("[[segments]]\ntype = \"straight\"\nlength = 0\n", "segments[0].length"),
        ];
        for (body, field) in cases {
            let e = parse_err(body);
            assert_eq!(e.field_path(), Some(field), "{e}");
        }
    }

    #[test]
    fn generator_fields_are_checked() {
        let cases = [
            (
                "[generator]\nbends = [1, 2]\nradii_d = [0.5]\n",
                "generator.radii_d[0]",
            ),
            (
                "[generator]\nbends = [1, 2]\nradii_d = []\n",
                "generator.radii_d",
            ),
            (
                "[generator]\nbends = [1, 2]\ndirections = []\n",
                "generator.directions",
            ),
            (
                "[generator]\nbends = [1, 2]\ndirections = [\"up\", \"north\"]\n",
                "generator.directions[1]",
            ),
            (
                "[generator]\nbends = [1, 2]\nfirst_directions = []\n",
                "generator.first_directions",
            ),
            (
                "[generator]\nbends = [1, 2]\nfirst_directions = [\"north\"]\n",
                "generator.first_directions[0]",
            ),
            (
                "[generator]\nbends = [1, 2]\ndiameters_mm = [100, 200]\n",
                "generator.diameters_mm[1]",
            ),
            ("[generator]\nbends = [1, 2, 3]\n", "generator.bends"),
            (
                "[generator]\nbends = 1\nlead_in_m = [0.3, 1.0]\n[start]\nbend = 0\n",
                "start",
            ),
            (
                "[generator]\nbends = 1\n[start]\nbend = 0\noffset_m = 2.0\n",
                "start.offset_m",
            ),
            ("[generator]\nbends = 1\nwiggle = 3\n", "generator.wiggle"),
            (
                "[[segments]]\ntype = \"straight\"\nlength = 1\n[generator]\nbends = 1\n",
                "generator",
            ),
        ];
        for (body, field) in cases {
            let e = parse_err(body);
            assert_eq!(e.field_path(), Some(field), "{e}");
        }
    }

    #[test]
    fn start_and_expectations() {
        let st = "[[segments]]\ntype = \"straight\"\nlength = 2\n";
        let ok = format!(
            "{st}[start]\noffset_m = 1.0\nroll_deg = 30\n\
             [[expect]]\nagent = \"scripted\"\nsuccess = true\nmin_distance_m = 1.5\n\
             [[expect]]\nagent = \"ppo\"\nmax_distance_m = 1.0\nmin_success_rate = 0.5\nepisodes = 10\n"
        );
        let sc = parse("t.toml", &format!("{HEAD}{ok}")).unwrap();
        assert_eq!(sc.expect.len(), 2);
        assert_eq!(sc.expect[0].success, Some(true));
        assert_eq!(sc.expect[1].episodes, Some(10));
        assert_eq!(sc.start.roll_deg, 30.0);

        let cases = [
            (format!("{st}[start]\nbend = 0\n"), "start.bend"),
            (
                format!("{st}[start]\nbend_fraction = 0.5\n"),
                "start.bend_fraction",
            ),
            (format!("{st}[start]\noffset_m = 0.2\n"), "start.offset_m"),
            (format!("{st}[[expect]]\nagent = \"\"\n"), "expect[0].agent"),
            (
                format!("{st}[[expect]]\nagent = \"a\"\nmin_distance_m = 2\nmax_distance_m = 1\n"),
                "expect[0].max_distance_m",
            ),
            (
                format!("{st}[[expect]]\nagent = \"a\"\nepisodes = 0\n"),
                "expect[0].episodes",
            ),
            (
                format!("{st}[[expect]]\nsuccess = true\n"),
                "expect[0].agent",
            ),
            (
                format!("{st}[[expect]]\nagent = \"a\"\nfirst_seed = 0\n"),
                "expect[0].first_seed",
            ),
            (
                format!("{st}[[expect]]\nagent = \"a\"\nfirst_seed = 990\nepisodes = 20\n"),
                "expect[0].first_seed",
            ),
            (
                format!("{st}[episode]\nmax_steps = 0\n"),
                "episode.max_steps",
            ),
        ];
        for (body, field) in cases {
            let e = parse_err(&body);
            assert_eq!(e.field_path(), Some(field), "{e}");
        }
    }

    #[test]
    fn names_are_identifiers() {
        let e = parse(
            "t.toml",
            "name = \"Has Space\"\ndescription = \"d\"\ndiameter_mm = 100\n",
        )
        .unwrap_err();
        assert_eq!(e.field_path(), Some("name"));
    }
}
