//! What the dynamics say of each joint over its range: the worst gravity load and the range of
//! M_jj over seeded, uniformly drawn poses. The arm's sizing check reads it, and so do
//! `armsim robot init` and `robot check` (armsim-robot).

use armsim_control::SplitMix64;
use armsim_dynamics::{crba, gravity, Multibody};
use armsim_model::RobotModel;
use nalgebra::DMatrix;

/// What the dynamics say of one joint over its range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLoad {
    /// max |g_j(q)| over the samples \[N·m\], link side.
    pub worst_gravity_load: f64,
    /// min and max of M_jj(q) over the samples \[kg·m²\].
    pub inertia: [f64; 2],
}

/// The sampled range of a joint: its limits, or ±π where it has none (continuous).
pub fn sample_range(lower: f64, upper: f64) -> (f64, f64) {
    let lo = if lower.is_finite() {
        lower.max(-1e3)
    } else {
        -std::f64::consts::PI
    };
    let hi = if upper.is_finite() {
        upper.min(1e3)
    } else {
        std::f64::consts::PI
    };
    (lo, hi)
}

/// The worst gravity load and the M_jj range of every joint over `home` and `samples` configurations
/// drawn uniformly within the limits (seeded: the same every time).
pub fn joint_loads(
    mb: &Multibody,
    model: &RobotModel,
    home: &[f64],
    samples: usize,
) -> Vec<JointLoad> {
    let n = model.dof();
    let mut ws = mb.workspace();
    let mut rng = SplitMix64::new(0x5eed_0fd2_1e00);
    let mut out = vec![
        JointLoad {
            worst_gravity_load: 0.0,
            inertia: [f64::INFINITY, 0.0],
        };
        n
    ];
    let mut g = vec![0.0; n];
    let mut m = DMatrix::zeros(n, n);
    let mut q = home.to_vec();
    for k in 0..=samples {
        if k > 0 {
            for (j, joint) in model.joints.iter().enumerate() {
                let (lo, hi) = sample_range(joint.lower, joint.upper);
                q[j] = rng.range(lo, hi);
            }
        }
        gravity(mb, &mut ws, &q, &mut g);
        crba(mb, &mut ws, &q, &mut m);
        for j in 0..n {
            let o = &mut out[j];
            o.worst_gravity_load = o.worst_gravity_load.max(g[j].abs());
            o.inertia[0] = o.inertia[0].min(m[(j, j)]);
            o.inertia[1] = o.inertia[1].max(m[(j, j)]);
        }
    }
    out
}
