//! The YAML text of a [`FollowJointTrajectoryGoal`], as `ros2 action send_goal` reads it.
//!
//! A small writer rather than a YAML crate: `serde_yaml` is deprecated, and its maintained
//! forks (`serde_norway`, `serde_yml`) format floats with `ryu`, which writes `1e-7`. The ROS 2
//! command line parses goals with PyYAML, a YAML 1.1 parser, for which a float needs a decimal
//! point and a signed exponent: `1e-7` would be read as the string "1e-7" and the goal refused.
//! [`yaml_float`] writes Rust's shortest round-trip digits (`{:?}`) in a form both YAML 1.1 and
//! 1.2 read as a float (`1.0e-7`), so every value reads back to the same `f64`. Joint names are
//! double-quoted (escaped), so any name is a string.

use crate::ros::{FollowJointTrajectoryGoal, RosDuration};
use std::fmt::Write;

/// `x` as a YAML float that reads back exactly in YAML 1.1 (PyYAML) and 1.2: the shortest
/// round-trip digits, always with a decimal point, an exponent always signed (`-0.25`, `3.0`,
/// `1.0e-7`, `1.5e+16`); `.nan`, `.inf`, `-.inf` for the non-finite values.
pub fn yaml_float(x: f64) -> String {
    if x.is_nan() {
        return ".nan".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { ".inf" } else { "-.inf" }.into();
    }
    let s = format!("{x:?}");
    let (mantissa, exponent) = match s.find(['e', 'E']) {
        Some(i) => (&s[..i], Some(&s[i + 1..])),
        None => (s.as_str(), None),
    };
    let mut out = String::with_capacity(s.len() + 3);
    out.push_str(mantissa);
    if !mantissa.contains('.') {
        out.push_str(".0");
    }
    if let Some(e) = exponent {
        out.push('e');
        if !e.starts_with(['-', '+']) {
            out.push('+');
        }
        out.push_str(e);
    }
    out
}

/// `s` as a double-quoted YAML string.
fn quoted(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            c if c.is_control() => {
                let _ = write!(out, "\\u{:04x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

fn flow_floats(out: &mut String, v: &[f64]) {
    out.push('[');
    for (i, x) in v.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        out.push_str(&yaml_float(*x));
    }
    out.push(']');
}

fn duration(out: &mut String, d: &RosDuration) {
    let _ = write!(out, "{{sec: {}, nanosec: {}}}", d.sec, d.nanosec);
}

impl FollowJointTrajectoryGoal {
    /// The goal as YAML: a top-level `trajectory:` mapping with `joint_names` and one `points`
    /// entry per point (`positions`, `velocities`, `accelerations`, `effort` as flow sequences,
    /// `time_from_start: {sec: S, nanosec: NS}`), ending with a newline.
    pub fn to_yaml(&self) -> String {
        let tr = &self.trajectory;
        let d = tr.joint_names.len();
        let mut out = String::with_capacity(96 + tr.points.len() * (120 + 72 * d));
        out.push_str("trajectory:\n  joint_names: [");
        for (i, name) in tr.joint_names.iter().enumerate() {
            if i > 0 {
                out.push_str(", ");
            }
            out.push_str(&quoted(name));
        }
        out.push_str("]\n");
        if tr.points.is_empty() {
            out.push_str("  points: []\n");
            return out;
        }
        out.push_str("  points:\n");
        for p in &tr.points {
            for (i, (key, v)) in [
                ("positions", &p.positions),
                ("velocities", &p.velocities),
                ("accelerations", &p.accelerations),
                ("effort", &p.effort),
            ]
            .into_iter()
            .enumerate()
            {
                out.push_str(if i == 0 { "  - " } else { "    " });
                out.push_str(key);
                out.push_str(": ");
                flow_floats(&mut out, v);
                out.push('\n');
            }
            out.push_str("    time_from_start: ");
            duration(&mut out, &p.time_from_start);
            out.push('\n');
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros::{JointTrajectory, JointTrajectoryPoint};

    /// YAML 1.1's float pattern (PyYAML's resolver, without the base-60 and `_` forms).
    fn is_yaml11_float(s: &str) -> bool {
        if [".nan", ".inf", "-.inf", "+.inf"].contains(&s) {
            return true;
        }
        let s = s.strip_prefix(['-', '+']).unwrap_or(s);
        let (m, e) = match s.find(['e', 'E']) {
            Some(i) => (&s[..i], Some(&s[i + 1..])),
            None => (s, None),
        };
        let Some((int, frac)) = m.split_once('.') else {
            return false;
        };
        let digits = |x: &str| x.chars().all(|c| c.is_ascii_digit());
        let exp_ok = e.is_none_or(|e| {
            e.len() > 1 && e.starts_with(['-', '+']) && digits(&e[1..]) && !e[1..].is_empty()
        });
        !int.is_empty() && digits(int) && digits(frac) && exp_ok
    }

    #[test]
    fn floats_read_back_exactly_and_are_floats_in_yaml_1_1() {
        let values = [
            0.0,
            -0.0,
            1.0,
            -3.0,
            0.1,
            0.004,
            1e-7,
            -2.5e-12,
            1.2345678901234567e-300,
            f64::MIN_POSITIVE,
            5e-324,
            1e16,
            -1.7976931348623157e308,
            123456789.125,
            std::f64::consts::PI,
            -9.613820653989335e-16,
        ];
        for x in values {
            let s = yaml_float(x);
            assert!(is_yaml11_float(&s), "{x:?} as {s}");
            let back: f64 = s.parse().unwrap();
            assert_eq!(back.to_bits(), x.to_bits(), "{x:?} as {s}");
        }
        assert_eq!(yaml_float(1e-7), "1.0e-7");
        assert_eq!(yaml_float(1e16), "1.0e+16");
        assert_eq!(yaml_float(-0.25), "-0.25");
        assert_eq!(yaml_float(3.0), "3.0");
        assert_eq!(yaml_float(f64::NAN), ".nan");
        assert_eq!(yaml_float(f64::NEG_INFINITY), "-.inf");
    }

    #[test]
    fn names_are_quoted_strings() {
        assert_eq!(quoted("joint_1"), "\"joint_1\"");
        assert_eq!(quoted("a\"b\\c"), "\"a\\\"b\\\\c\"");
        assert_eq!(quoted("yes"), "\"yes\"");
    }

    #[test]
    fn the_goal_as_yaml() {
        let point = |t: u32, x: f64| JointTrajectoryPoint {
            positions: vec![x, -x],
            velocities: vec![0.5, 0.0],
            accelerations: vec![1e-7, 2.0],
            effort: vec![],
            time_from_start: RosDuration { sec: 1, nanosec: t },
        };
        let goal = FollowJointTrajectoryGoal {
            trajectory: JointTrajectory {
                joint_names: vec!["j1".into(), "j2".into()],
                points: vec![point(0, 0.25), point(4_000_000, 1.0)],
            },
        };
        let expected = "trajectory:
  joint_names: [\"j1\", \"j2\"]
  points:
  - positions: [0.25, -0.25]
    velocities: [0.5, 0.0]
    accelerations: [1.0e-7, 2.0]
    effort: []
    time_from_start: {sec: 1, nanosec: 0}
  - positions: [1.0, -1.0]
    velocities: [0.5, 0.0]
    accelerations: [1.0e-7, 2.0]
    effort: []
    time_from_start: {sec: 1, nanosec: 4000000}
";
        assert_eq!(goal.to_yaml(), expected);
        let empty = FollowJointTrajectoryGoal::default().to_yaml();
        assert_eq!(empty, "trajectory:\n  joint_names: []\n  points: []\n");
    }
}
