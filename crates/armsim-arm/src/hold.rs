//! What a joint did during the second half of a hold: an unsettled e_ss window is either an
//! approach (the error still closing one way, as PD alone closes it on a sliding rotor) or a limit
//! cycle (the rotor keeps sliding back and forth). The two need different readings: an approach
//! would settle with a longer hold, a limit cycle never does.

/// A hold whose second half saw the sliding rotor reverse at least this many times is hunting (a
/// limit cycle): one reversal is an overshoot that comes back, two mean it swung through and back
/// again without stopping.
pub const HUNTING_REVERSALS: u32 = 2;

/// Observes one joint through the second half of one hold, period by period.
#[derive(Debug, Clone, Copy, Default)]
pub struct HoldTrace {
    /// Reversals of the sliding rotor: sign changes between successive periods in which the rotor
    /// slid (|θ̇_r| above the stick velocity), stuck periods in between ignored.
    pub reversals: u32,
    last_slide: i8,
    /// The sample of the last reversal, and the samples between the last two.
    last_reversal_at: usize,
    reversal_interval: usize,
    e_min: f64,
    e_max: f64,
    n: usize,
    surplus_sum: f64,
    friction_sum: f64,
    slid: usize,
}

/// The second half of a hold, summarised.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HoldMotion {
    /// Reversals of the sliding rotor ([`HoldTrace::reversals`]).
    pub reversals: u32,
    /// The rotor has reversed within twice the interval between its last two reversals: a cycle
    /// still going at its own pace, not a transient that reversed and then stopped reversing.
    pub still_reversing: bool,
    /// Half the peak-to-peak of e = q_ref − q \[rad\].
    pub swing: f64,
    /// While the rotor slid: the mean of sign(θ̇_r)·(g·T̂_at − T_at), how far the compensation
    /// exceeded the friction it met, in the direction of motion \[N·m\] (`None` where it never slid).
    /// Positive is over-compensation: energy put into the motion instead of taken out.
    pub compensation_surplus: Option<f64>,
    /// While the rotor slid: the mean of |T_at| \[N·m\] (`None` where it never slid).
    pub sliding_friction: Option<f64>,
}

impl HoldTrace {
    /// One control period: the error `e` \[rad\], the rotor velocity \[rad/s\], the stick velocity
    /// θ̇_st of the joint's friction \[rad/s\], the compensation g·T̂_at and the friction T_at \[N·m\].
    pub fn observe(
        &mut self,
        e: f64,
        rotor_velocity: f64,
        stick_velocity: f64,
        compensation: f64,
        friction: f64,
    ) {
        if self.n == 0 {
            self.e_min = e;
            self.e_max = e;
        }
        self.n += 1;
        self.e_min = self.e_min.min(e);
        self.e_max = self.e_max.max(e);
        if rotor_velocity.abs() > stick_velocity {
            let sign: i8 = if rotor_velocity > 0.0 { 1 } else { -1 };
            if self.last_slide != 0 && sign != self.last_slide {
                self.reversals += 1;
                self.reversal_interval = self.n - self.last_reversal_at;
                self.last_reversal_at = self.n;
            }
            self.last_slide = sign;
            let s = f64::from(sign);
            self.surplus_sum += s * (compensation - friction);
            self.friction_sum += friction.abs();
            self.slid += 1;
        }
    }

    /// The summary, `None` where nothing was observed.
    pub fn motion(&self) -> Option<HoldMotion> {
        (self.n > 0).then(|| {
            let slid = (self.slid > 0).then_some(self.slid as f64);
            HoldMotion {
                reversals: self.reversals,
                still_reversing: self.reversals >= 2
                    && self.n - self.last_reversal_at <= 2 * self.reversal_interval,
                swing: 0.5 * (self.e_max - self.e_min),
                compensation_surplus: slid.map(|k| self.surplus_sum / k),
                sliding_friction: slid.map(|k| self.friction_sum / k),
            }
        })
    }
}

impl HoldMotion {
    /// A limit cycle: at least [`HUNTING_REVERSALS`] reversals of the sliding rotor, the last of
    /// them within twice the interval between the last two ([`HoldMotion::still_reversing`]): an
    /// overshoot that swung back and then closed one way for longer is an approach.
    pub fn hunting(&self) -> bool {
        self.reversals >= HUNTING_REVERSALS && self.still_reversing
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const STICK: f64 = 1e-3;

    /// A sustained oscillation of period 2 s sampled at 1 ms over 4 s: four sign changes of the
    /// velocity, so four reversals; the swing is the amplitude.
    #[test]
    fn an_oscillation_is_hunting_with_its_amplitude() {
        let mut h = HoldTrace::default();
        let (a, w) = (0.004, std::f64::consts::PI);
        for k in 0..4000 {
            let t = k as f64 * 1e-3 + 0.25; // start off a velocity zero
            let v = 50.0 * a * w * (w * t).cos();
            // friction opposes the motion, the compensation exceeds it by 1e-3 N·m
            let f = 0.3 * v.signum();
            h.observe(a * (w * t).sin(), v, STICK, f + 1e-3 * v.signum(), f);
        }
        let m = h.motion().unwrap();
        assert_eq!(m.reversals, 4);
        assert!(m.hunting());
        assert!((m.swing - a).abs() < 1e-9, "swing {}", m.swing);
        assert!((m.compensation_surplus.unwrap() - 1e-3).abs() < 1e-12);
        assert!((m.sliding_friction.unwrap() - 0.3).abs() < 1e-12);
    }

    /// A first-order approach never reverses; stuck periods between slides in one sense do not
    /// count; a rotor that never slides has no surplus.
    #[test]
    fn an_approach_and_stick_slip_one_way_are_not_hunting() {
        let mut h = HoldTrace::default();
        for k in 0..4000 {
            let t = k as f64 * 1e-3;
            h.observe(
                0.05 * (-t / 60.0).exp(),
                -0.2 * (-t / 60.0).exp(),
                STICK,
                0.0,
                0.1,
            );
        }
        assert_eq!(h.motion().unwrap().reversals, 0);
        assert!(!h.motion().unwrap().hunting());

        let mut creep = HoldTrace::default();
        for k in 0..4000 {
            let v = if (k / 100) % 2 == 0 { 0.02 } else { 0.0 };
            creep.observe(0.001, v, STICK, 0.0, 0.1);
        }
        assert_eq!(creep.motion().unwrap().reversals, 0);

        let mut stuck = HoldTrace::default();
        stuck.observe(0.001, 0.0, STICK, 0.2, 0.1);
        assert_eq!(stuck.motion().unwrap().compensation_surplus, None);
        assert_eq!(HoldTrace::default().motion(), None);
    }
}
