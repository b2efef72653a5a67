//! Range checks of the motion-limit settings that both planners take (`tomp-optimal`,
//! `tomp-topp`): the torque scale and the jerk bounds. Each planner wraps the problem in its own
//! error type; the rule and its message are written once here.

/// A setting out of range: the field's name and why.
pub type SettingProblem = (&'static str, String);

/// The torque limit scale must be in (0, 1].
pub fn check_torque_scale(torque_scale: f64) -> Result<(), SettingProblem> {
    if torque_scale > 0.0 && torque_scale <= 1.0 {
        Ok(())
    } else {
        Err(("torque_scale", format!("{torque_scale} not in (0, 1]")))
    }
}

/// The jerk bound of every joint (`jerk_limit`), or the per-joint bounds (`jerk_limits`, one per
/// joint of an `nv`-joint robot), must be positive and finite.
pub fn check_jerk_limits(
    jerk_limit: f64,
    jerk_limits: Option<&[f64]>,
    nv: usize,
) -> Result<(), SettingProblem> {
    if !(jerk_limit.is_finite() && jerk_limit > 0.0) {
        return Err((
            "jerk_limit",
            format!("{jerk_limit} must be positive and finite"),
        ));
    }
    if let Some(j) = jerk_limits {
        if j.len() != nv {
            return Err((
                "jerk_limits",
                format!("{} entries, robot has {nv} joints", j.len()),
            ));
        }
        if let Some((i, v)) = j
            .iter()
            .enumerate()
            .find(|(_, v)| !(v.is_finite() && **v > 0.0))
        {
            return Err((
                "jerk_limits",
                format!("joint {i}: {v} must be positive and finite"),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_in_range_pass_and_each_problem_is_named() {
        assert!(check_torque_scale(1.0).is_ok() && check_torque_scale(0.97).is_ok());
        assert_eq!(check_torque_scale(0.0).unwrap_err().0, "torque_scale");
        assert_eq!(check_torque_scale(f64::NAN).unwrap_err().0, "torque_scale");
        assert!(check_jerk_limits(5000.0, Some(&[1.0, 2.0]), 2).is_ok());
        assert_eq!(
            check_jerk_limits(-1.0, None, 2).unwrap_err().0,
            "jerk_limit"
        );
        let (field, why) = check_jerk_limits(5000.0, Some(&[1.0]), 2).unwrap_err();
        assert_eq!(
            (field, why.as_str()),
            ("jerk_limits", "1 entries, robot has 2 joints")
        );
        let (_, why) = check_jerk_limits(5000.0, Some(&[1.0, f64::INFINITY]), 2).unwrap_err();
        assert_eq!(why, "joint 1: inf must be positive and finite");
    }
}
