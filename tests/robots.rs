//! The bundled robots' actuators are sized for their gravity loads (issue 3, item 3):
//! torque_limit ≥ 1.5 · max|g_j(q)|/n and ≥ max|g_j|/n + the friction envelope 0.44 N·m × size,
//! over a grid of the joint ranges (joints 2-5 move the loads; 7 values each, ranges clipped to ±π).

use armsim_dynamics::{gravity, Multibody, DEFAULT_GRAVITY};
use armsim_model::{load_urdf, ActuatorsFile, LoadOptions};
use nalgebra::Vector3;

#[test]
fn actuators_hold_the_worst_gravity_load_with_margin() {
    for name in ["ur5", "puma560"] {
        let urdf = std::path::PathBuf::from(format!("robots/{name}/robot.urdf"));
        let model = load_urdf(&urdf, &LoadOptions::default()).unwrap();
        let act = ActuatorsFile::load(&urdf.with_file_name("actuators.toml"), &model).unwrap();
        let mb = Multibody::new(&model, Vector3::from(DEFAULT_GRAVITY));
        let mut ws = mb.workspace();
        let n = model.dof();
        let range: Vec<(f64, f64)> = model
            .joints
            .iter()
            .map(|j| {
                (
                    j.lower.max(-std::f64::consts::PI),
                    j.upper.min(std::f64::consts::PI),
                )
            })
            .collect();
        let steps = 7usize;
        let mut gmax = vec![0.0f64; n];
        let mut g = vec![0.0; n];
        for idx in 0..steps.pow(4) {
            let mut q = vec![0.0; n];
            let mut k = idx;
            for j in 1..5 {
                let s = k % steps;
                k /= steps;
                q[j] = range[j].0 + (range[j].1 - range[j].0) * s as f64 / (steps - 1) as f64;
            }
            gravity(&mb, &mut ws, &q, &mut g);
            for j in 0..n {
                gmax[j] = gmax[j].max(g[j].abs());
            }
        }
        for (j, a) in act.joints.iter().enumerate() {
            let load = gmax[j] / a.gear_ratio;
            let need = (1.5 * load).max(load + 0.44 * a.friction_scale);
            assert!(
                a.torque_limit >= need,
                "{name} {}: limit {} < {need} (max |g| = {})",
                model.joints[j].name,
                a.torque_limit,
                gmax[j]
            );
        }
    }
}
