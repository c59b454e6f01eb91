//! The observation layout: the one place that says what every slot of an observation holds.
//!
//! `docs/observation.md` mirrors this table; a test fails when the two differ.

use crate::robot::layout::{NUM_ACTUATORS, NUM_JOINTS, NUM_MODULES, NUM_WHEELS};

/// One named block of consecutive observation values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Block {
    /// Block name as written in the document.
    pub name: &'static str,
    /// Number of values.
    pub len: usize,
    /// Unit and meaning, one line.
    pub meaning: &'static str,
}

/// The kinematic state set, in order.
pub const KINEMATIC: [Block; 7] = [
    Block {
        name: "joint_position",
        len: NUM_JOINTS,
        meaning: "J1..J6 angle (rad); positive J1, J2, J4, J5 close a V",
    },
    Block {
        name: "joint_velocity",
        len: NUM_JOINTS,
        meaning: "J1..J6 speed (rad/s)",
    },
    Block {
        name: "link_orientation",
        len: 4 * NUM_MODULES,
        meaning: "M1..M6 world orientation quaternion (x, y, z, w) each",
    },
    Block {
        name: "link_position",
        len: 3 * NUM_MODULES,
        meaning: "M1..M6 world position (m), x, y, z each",
    },
    Block {
        name: "wheel_position",
        len: 3 * NUM_WHEELS,
        meaning: "w1..w6 world position (m), x, y, z each",
    },
    Block {
        name: "wheel_velocity",
        len: NUM_WHEELS,
        meaning: "w1..w6 spin speed (rad/s), positive drives forward",
    },
    Block {
        name: "previous_action",
        len: NUM_ACTUATORS,
        meaning: "the last action applied, w1..w6, J1..J6, in [-1, 1]",
    },
];

/// Length of the kinematic state set.
pub const KINEMATIC_LEN: usize = {
    let mut n = 0;
    let mut i = 0;
    while i < KINEMATIC.len() {
        n += KINEMATIC[i].len;
        i += 1;
    }
    n
};

/// Name of the depth block that the visual state set appends (width × height values,
/// row-major, row 0 on top, normalised to [0, 1]).
pub const DEPTH_BLOCK: &str = "depth_image";

/// Which observation the environment returns.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StateSet {
    /// Joint, link and wheel kinematics plus the previous action.
    #[default]
    Kinematic,
    /// The kinematic set followed by the depth image.
    Visual,
}

/// Observation length for a state set with a `pixels`-value depth image.
pub fn observation_len(set: StateSet, pixels: usize) -> usize {
    match set {
        StateSet::Kinematic => KINEMATIC_LEN,
        StateSet::Visual => KINEMATIC_LEN + pixels,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Parses the table rows `| name | len | meaning |` of docs/observation.md.
    fn documented() -> Vec<(String, String)> {
        let text = include_str!("../../../docs/observation.md");
        text.lines()
            .filter(|l| l.starts_with("| `"))
            .map(|l| {
                let cells: Vec<&str> = l.trim_matches('|').split('|').map(str::trim).collect();
                (cells[0].trim_matches('`').to_string(), cells[1].to_string())
            })
            .collect()
    }

    #[test]
    fn document_matches_code() {
        let doc = documented();
        let mut code: Vec<(String, String)> = KINEMATIC
            .iter()
            .map(|b| (b.name.to_string(), b.len.to_string()))
            .collect();
        code.push((DEPTH_BLOCK.to_string(), "W×H".to_string()));
        assert_eq!(doc, code, "docs/observation.md and env::layout disagree");
        assert!(include_str!("../../../docs/observation.md")
            .contains(&format!("{KINEMATIC_LEN} values")));
    }
}
