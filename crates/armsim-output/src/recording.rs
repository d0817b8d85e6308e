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

impl JointSample {
    /// The ten values recorded as numbers, in [`Column::ALL`]'s order (the gain and the branch
    /// after them are written apart).
    pub fn values(&self) -> [f64; 10] {
        [
            self.q_ref,
            self.q,
            self.e,
            self.rotor_angle,
            self.rotor_velocity,
            self.motor_torque,
            self.control_torque,
            self.network_input,
            self.estimated_friction,
            self.friction,
        ]
    }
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
    let mut r = Vec::new();
    row_into(t, joints, &mut r);
    r
}

/// [`row`] into `out`, whose strings are cleared and written again: a recording that keeps one
/// buffer allocates nothing per row after the first.
pub fn row_into(t: f64, joints: &[JointSample], out: &mut Vec<String>) {
    use std::fmt::Write as _;
    out.resize_with(1 + Column::ALL.len() * joints.len(), String::new);
    let mut fields = out.iter_mut();
    let mut put = |args: std::fmt::Arguments| {
        if let Some(s) = fields.next() {
            s.clear();
            // Writing into a String cannot fail.
            let _ = s.write_fmt(args);
        }
    };
    put(format_args!("{t:.4}"));
    for x in joints {
        for v in x.values() {
            put(format_args!("{v:.7e}"));
        }
        put(format_args!("{:.7}", x.gain));
        put(format_args!("{}", x.branch));
    }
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

    /// A reused buffer gives every row as a fresh one does, whatever it held before (a longer row,
    /// other numbers); the text is the documented format.
    #[test]
    fn a_row_written_into_a_reused_buffer_is_the_fresh_row() {
        let sample = |k: f64| JointSample {
            q_ref: 1.0 / 3.0 * k,
            q: -2.5e-7 * k,
            e: 0.0,
            rotor_angle: 123.456 * k,
            rotor_velocity: -1e300,
            motor_torque: f64::MIN_POSITIVE,
            control_torque: -0.0,
            network_input: 7.0,
            estimated_friction: 0.18,
            friction: -0.2,
            gain: 1.0 + 1e-8 * k,
            branch: 3,
        };
        let mut buffer = Vec::new();
        row_into(9.0, &[sample(2.0), sample(3.0), sample(4.0)], &mut buffer);
        for (t, joints) in [
            (0.0005, vec![sample(1.0)]),
            (12.25, vec![sample(5.0), sample(6.0)]),
        ] {
            row_into(t, &joints, &mut buffer);
            assert_eq!(buffer, row(t, &joints));
        }
        let fresh = row(0.0005, &[sample(1.0)]);
        assert_eq!(fresh[0], "0.0005");
        assert_eq!(fresh[1], "3.3333333e-1");
        assert_eq!(fresh[5], "-1.0000000e300");
        assert_eq!(fresh[11], "1.0000000");
        assert_eq!(fresh[12], "3");
    }
}
