//! The recording of an arm run, `csv/<mode>/repNN.csv`: its columns and its row, defined once. The
//! arm writes it ([`header`], [`row`]), the renderer reads it back ([`Column::of`]) and the tests
//! build their recordings with the same two functions.
//!
//! A recording is `t_s` and then, for every joint in the robot's order, the twelve [`Column`]s named
//! `JOINT.SUFFIX` (`shoulder_pan_joint.q_rad`). The names carry the joint, so a serde row struct
//! cannot name them; [`JointSample`] is the typed row of one joint and [`Column`] its header.

/// The time column \[s\], first in every recording.
pub const TIME: &str = "t_s";

/// Per-joint values of one control instant, as recorded.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointSample {
    /// q_ref \[rad\].
    pub q_ref: f64,
    /// q \[rad\].
    pub q: f64,
    /// e = q_ref − q \[rad\].
    pub e: f64,
    /// θ_r \[rad\].
    pub rotor_angle: f64,
    /// θ̇_r \[rad/s\].
    pub rotor_velocity: f64,
    /// T_m applied over the period \[N·m\].
    pub motor_torque: f64,
    /// T_c \[N·m\].
    pub control_torque: f64,
    /// T_in, the network's torque input \[N·m\].
    pub network_input: f64,
    /// T̂_at \[N·m\].
    pub estimated_friction: f64,
    /// T_at, mean over the period \[N·m\].
    pub friction: f64,
    /// g on the network output.
    pub gain: f64,
    /// Friction branch code at the end of the period (armsim-actuator's `FrictionBranch` as a number).
    pub branch: u8,
}

/// One per-joint column of a recording, in the order written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Column {
    /// q_ref \[rad\].
    ReferenceAngle,
    /// q \[rad\].
    LinkAngle,
    /// e = q_ref − q \[rad\].
    Error,
    /// θ_r \[rad\].
    RotorAngle,
    /// θ̇_r \[rad/s\].
    RotorVelocity,
    /// T_m \[N·m\].
    MotorTorque,
    /// T_c \[N·m\].
    ControlTorque,
    /// T_in \[N·m\].
    NetworkInput,
    /// T̂_at \[N·m\].
    EstimatedFriction,
    /// T_at \[N·m\].
    Friction,
    /// g.
    Gain,
    /// The friction branch's code.
    FrictionBranch,
}

impl Column {
    /// Every column, in the order of a joint's block.
    pub const ALL: [Column; 12] = [
        Column::ReferenceAngle,
        Column::LinkAngle,
        Column::Error,
        Column::RotorAngle,
        Column::RotorVelocity,
        Column::MotorTorque,
        Column::ControlTorque,
        Column::NetworkInput,
        Column::EstimatedFriction,
        Column::Friction,
        Column::Gain,
        Column::FrictionBranch,
    ];

    /// The name after `JOINT.`, with its unit.
    pub fn suffix(self) -> &'static str {
        match self {
            Column::ReferenceAngle => "q_ref_rad",
            Column::LinkAngle => "q_rad",
            Column::Error => "e_rad",
            Column::RotorAngle => "theta_r_rad",
            Column::RotorVelocity => "rotor_velocity_rad_s",
            Column::MotorTorque => "T_m_Nm",
            Column::ControlTorque => "T_c_Nm",
            Column::NetworkInput => "T_in_Nm",
            Column::EstimatedFriction => "T_hat_at_Nm",
            Column::Friction => "T_at_Nm",
            Column::Gain => "g",
            Column::FrictionBranch => "friction_branch",
        }
    }

    /// The header of this column for `joint`: `JOINT.SUFFIX`.
    pub fn name(self, joint: &str) -> String {
        format!("{joint}.{}", self.suffix())
    }

    /// The joint and column a header names, if it is one of a joint's.
    pub fn of(header: &str) -> Option<(&str, Column)> {
        Column::ALL.iter().find_map(|&c| {
            header
                .strip_suffix(c.suffix())?
                .strip_suffix('.')
                .filter(|j| !j.is_empty())
                .map(|j| (j, c))
        })
    }
}

/// The header of a recording of `joints`: `t_s`, then each joint's [`Column::ALL`].
pub fn header<S: AsRef<str>>(joints: &[S]) -> Vec<String> {
    let mut h = Vec::with_capacity(1 + Column::ALL.len() * joints.len());
    h.push(TIME.to_string());
    for j in joints {
        h.extend(Column::ALL.iter().map(|c| c.name(j.as_ref())));
    }
    h
}

/// One row at time `t` \[s\]: `t` to 0.1 ms, every value to eight significant digits (`{:.7e}`), g
/// to seven decimals, the branch as its code.
pub fn row(t: f64, joints: &[JointSample]) -> Vec<String> {
    let e7 = |v: f64| format!("{v:.7e}");
    let mut r = Vec::with_capacity(1 + Column::ALL.len() * joints.len());
    r.push(format!("{t:.4}"));
    for x in joints {
        r.extend([
            e7(x.q_ref),
            e7(x.q),
            e7(x.e),
            e7(x.rotor_angle),
            e7(x.rotor_velocity),
            e7(x.motor_torque),
            e7(x.control_torque),
            e7(x.network_input),
            e7(x.estimated_friction),
            e7(x.friction),
            format!("{:.7}", x.gain),
            x.branch.to_string(),
        ]);
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_header_names_its_joint_and_column_back() {
        let h = header(&["a", "wrist.2"]);
        assert_eq!(h.len(), 1 + 2 * Column::ALL.len());
        assert_eq!(h[0], TIME);
        for (k, name) in h[1..].iter().enumerate() {
            let joint = ["a", "wrist.2"][k / Column::ALL.len()];
            assert_eq!(
                Column::of(name),
                Some((joint, Column::ALL[k % Column::ALL.len()]))
            );
        }
        assert_eq!(Column::of("t_s"), None);
        assert_eq!(Column::of(".q_rad"), None);
        assert_eq!(Column::of("a.q_ref"), None);
    }

    #[test]
    fn a_row_has_a_field_per_header_column() {
        let s = JointSample {
            gain: 1.25,
            branch: 3,
            q: -0.5,
            ..Default::default()
        };
        let r = row(1.23456, &[s, s]);
        assert_eq!(r.len(), header(&["a", "b"]).len());
        assert_eq!(r[0], "1.2346");
        assert_eq!(r[2], "-5.0000000e-1");
        assert_eq!(r[11], "1.2500000");
        assert_eq!(r[12], "3");
    }
}
