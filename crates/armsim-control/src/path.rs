//! One joint's reference over one segment of a trajectory: a minimum-jerk move, a clamped cubic
//! spline through timed waypoints, or a table sampled at a fixed step (a Cartesian path solved by IK).
//! Each is at rest before its start, and holds its last value after its end.

use crate::trajectory::{MinimumJerkMove, Reference};

/// A clamped cubic spline `q(t)` through knots `(t_i, q_i)`, with zero velocity at both ends: C²
/// inside, at rest at the ends.
#[derive(Debug, Clone, PartialEq)]
pub struct CubicSpline {
    /// Knot times \[s\], absolute, strictly increasing, at least two.
    times: Vec<f64>,
    /// Knot positions \[rad\].
    values: Vec<f64>,
    /// Second derivatives at the knots \[rad/s²\].
    second: Vec<f64>,
}

impl CubicSpline {
    /// The clamped spline through `times` (strictly increasing, at least two) and `values`; `None`
    /// when the knots are not strictly increasing or the lengths differ.
    pub fn clamped(times: Vec<f64>, values: Vec<f64>) -> Option<Self> {
        let n = times.len();
        if n < 2
            || values.len() != n
            || times
                .windows(2)
                .any(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
        {
            return None;
        }
        // Tridiagonal system for the second derivatives M_i with q'(t_0) = q'(t_n) = 0:
        // h_{i-1} M_{i-1} + 2(h_{i-1} + h_i) M_i + h_i M_{i+1} = 6 (d_i − d_{i-1}), d_i = Δq_i/h_i;
        // ends: 2 h_0 M_0 + h_0 M_1 = 6 d_0, h_{n-2} M_{n-2} + 2 h_{n-2} M_{n-1} = −6 d_{n-2}.
        let h: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
        let d: Vec<f64> = (0..n - 1)
            .map(|i| (values[i + 1] - values[i]) / h[i])
            .collect();
        let mut sub = vec![0.0; n];
        let mut diag = vec![0.0; n];
        let mut sup = vec![0.0; n];
        let mut rhs = vec![0.0; n];
        diag[0] = 2.0 * h[0];
        sup[0] = h[0];
        rhs[0] = 6.0 * d[0];
        for i in 1..n - 1 {
            sub[i] = h[i - 1];
            diag[i] = 2.0 * (h[i - 1] + h[i]);
            sup[i] = h[i];
            rhs[i] = 6.0 * (d[i] - d[i - 1]);
        }
        sub[n - 1] = h[n - 2];
        diag[n - 1] = 2.0 * h[n - 2];
        rhs[n - 1] = -6.0 * d[n - 2];
        // Thomas algorithm (the matrix is strictly diagonally dominant).
        for i in 1..n {
            let w = sub[i] / diag[i - 1];
            diag[i] -= w * sup[i - 1];
            rhs[i] -= w * rhs[i - 1];
        }
        let mut second = vec![0.0; n];
        second[n - 1] = rhs[n - 1] / diag[n - 1];
        for i in (0..n - 1).rev() {
            second[i] = (rhs[i] - sup[i] * second[i + 1]) / diag[i];
        }
        Some(CubicSpline {
            times,
            values,
            second,
        })
    }

    /// Start and end time \[s\].
    pub fn span(&self) -> (f64, f64) {
        (self.times[0], self.times[self.times.len() - 1])
    }

    /// The reference at `t`; before the first knot and after the last, at rest there.
    pub fn sample(&self, t: f64) -> Reference {
        let (t0, t1) = self.span();
        if t <= t0 || t >= t1 {
            let q = if t <= t0 {
                self.values[0]
            } else {
                self.values[self.values.len() - 1]
            };
            return Reference {
                position: q,
                velocity: 0.0,
                acceleration: 0.0,
            };
        }
        let i = match self.times.partition_point(|&x| x <= t) {
            0 => 0,
            k => (k - 1).min(self.times.len() - 2),
        };
        let h = self.times[i + 1] - self.times[i];
        let (a, b) = (self.times[i + 1] - t, t - self.times[i]);
        let (m0, m1) = (self.second[i], self.second[i + 1]);
        let (y0, y1) = (self.values[i], self.values[i + 1]);
        let position = m0 * a * a * a / (6.0 * h)
            + m1 * b * b * b / (6.0 * h)
            + (y0 / h - m0 * h / 6.0) * a
            + (y1 / h - m1 * h / 6.0) * b;
        let velocity =
            -m0 * a * a / (2.0 * h) + m1 * b * b / (2.0 * h) + (y1 - y0) / h - (m1 - m0) * h / 6.0;
        let acceleration = (m0 * a + m1 * b) / h;
        Reference {
            position,
            velocity,
            acceleration,
        }
    }
}

/// A reference tabulated at a fixed step from `start` (position, velocity, acceleration per row),
/// linearly interpolated between rows; at rest at the first row before and the last row after.
#[derive(Debug, Clone, PartialEq)]
pub struct SampledPath {
    /// Time of the first row \[s\], absolute.
    pub start: f64,
    /// Step between rows \[s\], > 0.
    pub step: f64,
    /// Rows, at least two.
    pub rows: Vec<Reference>,
}

impl SampledPath {
    /// End time \[s\].
    pub fn end(&self) -> f64 {
        self.start + self.step * (self.rows.len() - 1) as f64
    }

    /// The reference at `t`.
    pub fn sample(&self, t: f64) -> Reference {
        let last = self.rows.len() - 1;
        let at_rest = |r: Reference| Reference {
            position: r.position,
            velocity: 0.0,
            acceleration: 0.0,
        };
        if t <= self.start {
            return at_rest(self.rows[0]);
        }
        if t >= self.end() {
            return at_rest(self.rows[last]);
        }
        let x = (t - self.start) / self.step;
        let i = (x.floor() as usize).min(last - 1);
        let f = x - i as f64;
        let (r0, r1) = (self.rows[i], self.rows[i + 1]);
        let lerp = |a: f64, b: f64| a + f * (b - a);
        Reference {
            position: lerp(r0.position, r1.position),
            velocity: lerp(r0.velocity, r1.velocity),
            acceleration: lerp(r0.acceleration, r1.acceleration),
        }
    }
}

/// One joint's reference over one segment.
#[derive(Debug, Clone, PartialEq)]
pub enum JointPath {
    /// A minimum-jerk move (`targets` segments).
    MinimumJerk(MinimumJerkMove),
    /// A clamped cubic spline (`waypoints` and `file` segments).
    Spline(CubicSpline),
    /// A tabulated reference (`cartesian` segments, solved by IK).
    Sampled(SampledPath),
}

impl JointPath {
    /// The reference at `t` \[s\], absolute.
    pub fn sample(&self, t: f64) -> Reference {
        match self {
            JointPath::MinimumJerk(m) => m.sample(t),
            JointPath::Spline(s) => s.sample(t),
            JointPath::Sampled(s) => s.sample(t),
        }
    }

    /// The position at the end of the segment's motion \[rad\].
    pub fn end_position(&self) -> f64 {
        self.sample(f64::INFINITY).position
    }
}
