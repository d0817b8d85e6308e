//! The bundled robots' actuators are sized for their gravity loads (issue 3, item 3):
//! torque_limit ≥ 1.5 · max|g_j(q)|/n and ≥ max|g_j|/n + the friction envelope 0.44 N·m × size,
//! over a grid of the joint ranges (joints 2-5 move the loads; 7 values each, ranges clipped to ±π).

use armsim_dynamics::{gravity, Multibody, DEFAULT_GRAVITY};
use armsim_model::{load_urdf, ActuatorsFile, LoadOptions};
use nalgebra::Vector3;
use std::path::Path;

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
        for (j, drive) in act.joints.iter().enumerate() {
            let a = drive.harmonic().expect("a harmonic drive");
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

/// A locked joint is merged like a fixed joint at its position: the gripper fixture with its two
/// fingers locked has two degrees of freedom, and at every sampled pose its gravity torques and its
/// finger's world pose equal those of the unlocked model with the fingers at the locked position
/// (the same rigid bodies, summed in another order: to 1e-12 relative).
#[test]
fn locked_fingers_are_merged_at_their_position() {
    use armsim_dynamics::{forward_kinematics, link_pose};
    let dir = std::path::Path::new("tests/fixtures/gripper_arm");
    let urdf = dir.join("robot.urdf");
    let locked = ActuatorsFile::locked(&dir.join("actuators.toml")).unwrap();
    assert_eq!(locked.len(), 2);
    let free = load_urdf(&urdf, &LoadOptions::default()).unwrap();
    let fixed = load_urdf(
        &urdf,
        &LoadOptions {
            locked: locked.clone(),
            ..Default::default()
        },
    )
    .unwrap();
    // Free, finger_joint2 follows finger_joint1 (<mimic>): three degrees of freedom.
    assert_eq!((free.dof(), fixed.dof()), (3, 2));
    assert_eq!(fixed.locked_joints.len(), 2);
    ActuatorsFile::load(&dir.join("actuators.toml"), &fixed).unwrap();
    let (mf, ml) = (
        Multibody::new(&free, Vector3::from(DEFAULT_GRAVITY)),
        Multibody::new(&fixed, Vector3::from(DEFAULT_GRAVITY)),
    );
    let (mut wf, mut wl) = (mf.workspace(), ml.workspace());
    let finger = |m: &armsim_model::RobotModel| m.link_index("finger2").unwrap();
    for k in 0..20 {
        let (a, b) = (-2.0 + 0.2 * k as f64, 1.5 - 0.15 * k as f64);
        let (mut gf, mut gl) = (vec![0.0; 3], vec![0.0; 2]);
        gravity(&mf, &mut wf, &[a, b, 0.02], &mut gf);
        gravity(&ml, &mut wl, &[a, b], &mut gl);
        for j in 0..2 {
            assert!(
                (gf[j] - gl[j]).abs() <= 1e-12 * gf[j].abs().max(1.0),
                "joint {j}: {} vs {}",
                gf[j],
                gl[j]
            );
        }
        forward_kinematics(&mf, &mut wf, &[a, b, 0.02]);
        forward_kinematics(&ml, &mut wl, &[a, b]);
        let (pf, pl) = (
            link_pose(&mf, &wf, finger(&free)).pos,
            link_pose(&ml, &wl, finger(&fixed)).pos,
        );
        assert!((pf - pl).norm() < 1e-12, "{pf} vs {pl}");
    }
}

/// Locking refuses a value outside the joint's limits and a name that is no moving joint, naming
/// the joint; an actuators table for a locked joint is refused.
#[test]
fn bad_locks_are_refused_naming_the_joint() {
    let urdf = std::path::Path::new("tests/fixtures/gripper_arm/robot.urdf");
    let lock = |name: &str, v: f64| {
        load_urdf(
            urdf,
            &LoadOptions {
                locked: [(name.to_string(), v)].into(),
                ..Default::default()
            },
        )
        .map(|_| ())
        .unwrap_err()
        .to_string()
    };
    let e = lock("finger_joint1", 0.5);
    assert!(
        e.contains("finger_joint1") && e.contains("within its limits"),
        "{e}"
    );
    let e = lock("hand_mount", 0.0);
    assert!(
        e.contains("hand_mount") && e.contains("not a moving joint"),
        "{e}"
    );
    let model = load_urdf(
        urdf,
        &LoadOptions {
            locked: [
                ("finger_joint1".to_string(), 0.0),
                ("finger_joint2".to_string(), 0.0),
            ]
            .into(),
            ..Default::default()
        },
    )
    .unwrap();
    let text = std::fs::read_to_string("tests/fixtures/gripper_arm/actuators.toml").unwrap()
        + "\n[joints.finger_joint1]\ngear_ratio = 100\nrotor_inertia = 1e-4\nstiffness = 1e4\ntorque_limit = 0.3\nkp = 2.5\n";
    let e = ActuatorsFile::parse(&text, std::path::Path::new("a.toml"), &model)
        .unwrap_err()
        .to_string();
    assert!(e.contains("finger_joint1") && e.contains("locked"), "{e}");
}

/// A spec names a robot by folder or by URDF: a URDF needs `actuators`; a folder's `robot.toml`
/// refers to a URDF elsewhere (relative to the folder) that is never copied; the spec's relative
/// paths resolve beside it. The gripper fixture then runs with its fingers locked.
#[test]
fn a_spec_names_a_urdf_or_a_folder_that_refers_to_one() {
    use armsim_arm::setup::prepare;
    use armsim_arm::spec::ExperimentSpec;
    let root = std::env::current_dir().unwrap();
    let text = |robot: &str, extra: &str| {
        format!(
            "robot = \"{robot}\"\n{extra}\nengine = \"featherstone\"\nmodes = [\"none\"]\nrepetitions = 1\n[trajectory]\n[[trajectory.segments]]\nduration = 1.0\nhold = 0.5\ntargets = {{ elbow = 0.2 }}\n[outputs]\ncsv = false\nplots = false\n"
        )
    };
    let urdf = root.join("tests/fixtures/gripper_arm/robot.urdf");
    let s = ExperimentSpec::parse(&text(urdf.to_str().unwrap(), ""), "s.toml").unwrap();
    let e = prepare(&s, "s.toml").map(|_| ()).unwrap_err().to_string();
    assert!(e.contains("s.toml") && e.contains("actuators = "), "{e}");

    let actuators = root.join("tests/fixtures/gripper_arm/actuators.toml");
    let extra = format!("actuators = \"{}\"", actuators.display());
    let s = ExperimentSpec::parse(&text(urdf.to_str().unwrap(), &extra), "s.toml").unwrap();
    let arm = prepare(&s, "s.toml").unwrap();
    assert_eq!(arm.joints.len(), 2);

    let dir = tempfile::tempdir().unwrap();
    let folder = dir.path().join("myrobot");
    std::fs::create_dir(&folder).unwrap();
    std::fs::copy(&actuators, folder.join("actuators.toml")).unwrap();
    let relative = pathdiff(&urdf, &folder);
    std::fs::write(
        folder.join("robot.toml"),
        format!("urdf = \"{}\"\n", relative.display()),
    )
    .unwrap();
    let mut s = ExperimentSpec::parse(&text("myrobot", ""), "s.toml").unwrap();
    s.spec_dir = dir.path().to_path_buf();
    let arm = prepare(&s, "s.toml").unwrap();
    assert_eq!(arm.model.source, folder.join(&relative));
    let cancel = std::sync::atomic::AtomicBool::new(false);
    let featherstone =
        |arm: &armsim_arm::setup::ArmModel| -> Box<dyn armsim_arm::engine::LinkEngine> {
            Box::new(armsim_arm::engine::FeatherstoneEngine::new(
                arm.multibody.clone(),
                &arm.home,
            ))
        };
    let runs =
        armsim_arm::experiment::run_experiment(&arm, &featherstone, &cancel, &|_, _| {}).unwrap();
    assert!(runs[0].repetitions[0].steady_state_error[1][0].is_some());

    std::fs::write(folder.join("robot.toml"), "urdf = \"nowhere.urdf\"\n").unwrap();
    let e = prepare(&s, "s.toml").map(|_| ()).unwrap_err().to_string();
    assert!(
        e.contains("robot.toml") && e.contains("nowhere.urdf"),
        "{e}"
    );
    std::fs::write(folder.join("robot.toml"), "urdf = \"x\"\ncolour = 1\n").unwrap();
    let e = prepare(&s, "s.toml").map(|_| ()).unwrap_err().to_string();
    assert!(e.contains("robot.toml:2") && e.contains("colour"), "{e}");
}

/// `to` relative from `from` (both absolute), by `..` steps.
fn pathdiff(to: &std::path::Path, from: &std::path::Path) -> std::path::PathBuf {
    let (t, f): (Vec<_>, Vec<_>) = (to.components().collect(), from.components().collect());
    let common = t.iter().zip(&f).take_while(|(a, b)| a == b).count();
    let mut p = std::path::PathBuf::new();
    for _ in common..f.len() {
        p.push("..");
    }
    for c in &t[common..] {
        p.push(c);
    }
    p
}

/// `armsim run`'s setup warns of a torsion mode it cannot resolve: the gripper fixture's elbow made
/// 1e4 × stiffer (√(K/M) about 40,000 rad/s against 1 rad per 1 ms step) is named; the fixture as
/// committed is not.
#[test]
fn an_unresolved_torsion_mode_is_a_warning_naming_the_joint() {
    use armsim_arm::setup::prepare;
    use armsim_arm::spec::ExperimentSpec;
    let root = std::env::current_dir().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string("tests/fixtures/gripper_arm/actuators.toml").unwrap();
    let stiff = dir.path().join("stiff.toml");
    let (head, tail) = text.split_once("[joints.elbow]").unwrap();
    std::fs::write(
        &stiff,
        format!(
            "{head}[joints.elbow]{}",
            tail.replacen("stiffness = 1e4", "stiffness = 1e8", 1)
        ),
    )
    .unwrap();
    let spec = |actuators: &Path| {
        ExperimentSpec::parse(
            &format!(
                "robot = \"{}\"\nactuators = \"{}\"\nengine = \"featherstone\"\nmodes = [\"none\"]\nrepetitions = 1\n[trajectory]\n[[trajectory.segments]]\nduration = 1.0\nhold = 0.5\ntargets = {{ elbow = 0.2 }}\n",
                root.join("tests/fixtures/gripper_arm/robot.urdf").display(),
                actuators.display()
            ),
            "s.toml",
        )
        .unwrap()
    };
    let arm = prepare(&spec(&stiff), "s.toml").unwrap();
    assert!(
        arm.warnings
            .iter()
            .any(|w| w.contains("elbow") && w.contains("not resolved")),
        "{:?}",
        arm.warnings
    );
    assert!(!arm.warnings.iter().any(|w| w.contains("shoulder")));
    let arm = prepare(
        &spec(&root.join("tests/fixtures/gripper_arm/actuators.toml")),
        "s.toml",
    )
    .unwrap();
    assert!(arm.warnings.is_empty(), "{:?}", arm.warnings);
}

/// A `<mimic>` follower is honoured on both engines (issue 12): the parallelogram fixture (`level`
/// follows `lift` with multiplier −1, finger_right follows the locked finger_left) has two drives;
/// one repetition of PD alone (a 2 s move of both drives, a 4 s hold) on rapier, whose coupling is
/// a spring with its reaction one step late, follows Featherstone's exact constraint. The gap is the
/// spring's and the engines' own (rapier's implicit gyroscopic term), shrinking with dt: measured
/// 1.57e-3° on the trajectories at 1 ms, 9.9e-4° at 0.5 ms (ratio 1.59: O(dt) with a smaller
/// part that is not), 2.6e-7° on e_ss. Bounds: 0.01° (a fifth of the dead band), 1e-5°, and a
/// ratio above 1.4.
#[test]
fn a_mimic_follower_runs_on_both_engines_and_they_agree() {
    use armsim_arm::setup::prepare;
    use armsim_arm::spec::ExperimentSpec;
    let root = std::env::current_dir().unwrap();
    let compare = |dt: f64| {
        let text = format!(
            "robot = \"{}\"\nengine = \"featherstone\"\nphysics_dt = {dt}\nmodes = [\"none\"]\nrepetitions = 1\n[trajectory]\n[[trajectory.segments]]\nduration = 2.0\nhold = 4.0\ntargets = {{ yaw = 0.35, lift = 0.24 }}\n[outputs]\ncsv = false\nplots = false\n",
            root.join("tests/fixtures/mimic_arm").display()
        );
        let spec = ExperimentSpec::parse(&text, "s.toml").unwrap();
        let arm = prepare(&spec, "s.toml").unwrap();
        assert_eq!(arm.joints.len(), 2);
        assert_eq!(arm.model.mimic_joints.len(), 1);
        let mode = armsim_control::CompensationMode::None;
        let gains = vec![[1.0; 2]; 2];
        let mut f = armsim_arm::engine::FeatherstoneEngine::new(arm.multibody.clone(), &arm.home);
        let a = armsim_arm::run::run_repetition(&arm, &mut f, mode, &gains, 1).unwrap();
        let mut r = armsim_arm::setup::rapier_engine(&arm).unwrap();
        let b = armsim_arm::run::run_repetition(&arm, &mut r, mode, &gains, 1).unwrap();
        let mut dq = 0.0f64;
        for ((_, x), (_, y)) in a.samples.iter().zip(&b.samples) {
            for j in 0..2 {
                dq = dq.max((x[j].q - y[j].q).abs().to_degrees());
            }
        }
        let mut de = 0.0f64;
        for j in 0..2 {
            let (x, y) = (
                a.steady_state_error[j][0].unwrap(),
                b.steady_state_error[j][0].unwrap(),
            );
            de = de.max((x - y).abs().to_degrees());
        }
        (dq, de, a.steady_state_error[1][0].unwrap().to_degrees())
    };
    let (dq1, de1, ess) = compare(1e-3);
    let (dq2, _, _) = compare(5e-4);
    eprintln!("dq {dq1:.3e} deg (0.5 ms: {dq2:.3e}), de {de1:.3e} deg, lift e_ss {ess:.4} deg");
    assert!(dq1 < 0.01, "trajectories differ by {dq1} deg");
    assert!(de1 < 1e-5, "e_ss differ by {de1} deg");
    assert!(
        dq1 / dq2 > 1.4,
        "difference not shrinking with dt: {dq1} vs {dq2}"
    );
}

/// The parallelogram fixture's folder and its model with the actuators file's locks.
fn mimic_fixture() -> (&'static Path, armsim_model::RobotModel) {
    let dir = Path::new("tests/fixtures/mimic_arm");
    let locked = ActuatorsFile::locked(&dir.join("actuators.toml")).unwrap();
    let options = LoadOptions {
        locked,
        ..Default::default()
    };
    (dir, load_urdf(&dir.join("robot.urdf"), &options).unwrap())
}

/// A drive table for a `<mimic>` follower is refused, saying it follows its leader and what to do.
#[test]
fn a_drive_table_for_a_mimic_follower_is_refused() {
    let (dir, model) = mimic_fixture();
    let text = std::fs::read_to_string(dir.join("actuators.toml")).unwrap()
        + "\n[joints.level]\ngear_ratio = 100\nrotor_inertia = 1e-4\nstiffness = 1e4\ntorque_limit = 0.3\nkp = 2.5\n";
    let e = ActuatorsFile::parse(&text, Path::new("a.toml"), &model)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("a.toml:")
            && e.contains("`level` mimics `lift`")
            && e.contains("remove this table"),
        "{e}"
    );
}

/// An arm whose joints are all `ideal` (position servos, no drive model) moves as its reference
/// prescribes, and the servos' torques are the reference's inverse dynamics, on both engines.
///
/// Each servo is K = M_jj ω², D = 2 M_jj ω with ω = 1/dt, fed forward with g_j(q) + M_jj q̈_ref; what
/// that misses, τ_u (the coupling Σ_k≠j M_jk q̈_k, Coriolis terms, M_jj's change from home), moves the
/// link by τ_u/K with no overshoot (critical damping). So |e_j| ≤ 1.2 max|τ_u,j|/K_j, with τ_u taken
/// from RNEA along the reference and 20% for the discrete step and the other joints' own lags
/// (measured: 1.00 of max|τ_u|/K on both engines). With `feedforward = "inverse_dynamics"` τ_u is
/// gone but for the feed-forward being held over a step from its start, a lag of τ̇ dt/2 that moves
/// the link by Δτ/(2K), Δτ the needed torque's change per step: bound max|Δτ_j|/K_j, twice that
/// (measured 0.15 of it, 1.1e-8 rad against 1.2e-5 with gravity alone). The servo's torque over a step then equals
/// RNEA(q_ref, q̇_ref, q̈_ref) at the step's start up to what e and the step's half-step velocity
/// change, O(dt) of the torque's rate: within 0.5% of the joint's peak torque (measured 0.17%, on
/// the lightest wrist as it stops).
#[test]
fn ideal_joints_follow_their_reference_with_its_inverse_dynamics() {
    use armsim_arm::setup::prepare;
    use armsim_arm::spec::ExperimentSpec;
    use armsim_dynamics::rnea;
    let root = std::env::current_dir().unwrap();
    for (engine, feedforward) in [
        ("featherstone", "gravity"),
        ("rapier", "gravity"),
        ("featherstone", "inverse_dynamics"),
        ("rapier", "inverse_dynamics"),
    ] {
        let inverse_dynamics = feedforward == "inverse_dynamics";
        let text = format!(
            "robot = \"{}\"\nengine = \"{engine}\"\nfeedforward = \"{feedforward}\"\nideal = [\"shoulder_pan_joint\", \"shoulder_lift_joint\", \"elbow_joint\", \"wrist_1_joint\", \"wrist_2_joint\", \"wrist_3_joint\"]\nmodes = [\"none\"]\nrepetitions = 1\n[trajectory]\n[[trajectory.segments]]\nduration = 1.5\nhold = 0.5\ntargets = {{ shoulder_pan_joint = 0.6, shoulder_lift_joint = -0.5, elbow_joint = 0.7, wrist_1_joint = -0.4, wrist_2_joint = 0.5, wrist_3_joint = 0.8 }}\n[outputs]\ncsv = false\nplots = false\n",
            root.join("robots/ur5").display()
        );
        let spec = ExperimentSpec::parse(&text, "s.toml").unwrap();
        let arm = prepare(&spec, "s.toml").unwrap();
        let n = arm.joints.len();
        assert!(arm.joints.iter().all(|j| j.is_ideal()));
        let mode = armsim_control::CompensationMode::None;
        let gains = vec![[1.0; 2]; n];
        let mut eng = armsim_arm::setup::engine_factory(arm.spec.engine)(&arm);
        let rep = armsim_arm::run::run_repetition(&arm, eng.as_mut(), mode, &gains, 1).unwrap();
        // Per sample, the reference's inverse dynamics τ and the servo's feed-forward g + M_jj q̈_ref.
        let mut ws = arm.multibody.workspace();
        let mut g = vec![0.0; n];
        let inverse: Vec<(Vec<f64>, Vec<f64>)> = rep
            .samples
            .iter()
            .map(|(t, _)| {
                let seg = &arm.trajectory.segments[arm.trajectory.segment_at(*t)];
                let r: Vec<_> = (0..n).map(|j| seg.moves[j].sample(*t)).collect();
                let q: Vec<f64> = r.iter().map(|x| x.position).collect();
                let qd: Vec<f64> = r.iter().map(|x| x.velocity).collect();
                let qdd: Vec<f64> = r.iter().map(|x| x.acceleration).collect();
                let mut tau = vec![0.0; n];
                rnea(&arm.multibody, &mut ws, &q, &qd, &qdd, &mut tau);
                armsim_dynamics::gravity(&arm.multibody, &mut ws, &q, &mut g);
                let ff = if inverse_dynamics {
                    tau.clone()
                } else {
                    (0..n)
                        .map(|j| g[j] + arm.joints[j].link_inertia * qdd[j])
                        .collect()
                };
                (tau, ff)
            })
            .collect();
        let mut missed = vec![0.0f64; n];
        let mut peak = vec![0.0f64; n];
        let mut step_change = vec![0.0f64; n];
        for (k, (tau, ff)) in inverse.iter().enumerate() {
            for j in 0..n {
                missed[j] = missed[j].max((tau[j] - ff[j]).abs());
                peak[j] = peak[j].max(tau[j].abs());
                if k > 0 {
                    step_change[j] = step_change[j].max((tau[j] - inverse[k - 1].0[j]).abs());
                }
            }
        }
        let mut worst_e = 0.0f64;
        let mut max_e = 0.0f64;
        let mut worst_torque = 0.0f64;
        for ((t, x), (tau, _)) in rep.samples.iter().zip(&inverse) {
            for j in 0..n {
                let k = arm.joints[j].ideal.unwrap().stiffness;
                let bound = if inverse_dynamics {
                    step_change[j] / k + 1e-12
                } else {
                    1.2 * missed[j] / k + 1e-12
                };
                assert!(
                    x[j].e.abs() <= bound,
                    "{engine} {} at {t}: |e| {} > {bound}",
                    arm.joints[j].name,
                    x[j].e.abs()
                );
                worst_e = worst_e.max(x[j].e.abs() / bound.max(1e-300));
                max_e = max_e.max(x[j].e.abs());
                let dtau = (x[j].motor_torque - tau[j]).abs() / peak[j];
                worst_torque = worst_torque.max(dtau);
                assert!(
                    dtau < 5e-3,
                    "{engine} {} at {t}: servo torque {} against RNEA {} (peak {})",
                    arm.joints[j].name,
                    x[j].motor_torque,
                    tau[j],
                    peak[j]
                );
            }
        }
        eprintln!(
            "{engine}, {feedforward}: worst |e| {max_e:.2e} rad, at {worst_e:.3} of its bound; servo torque against RNEA: {worst_torque:.2e} of the peak"
        );
    }
}

/// `ideal` in actuators.toml: the listed joint needs no table and becomes ideal; a table for it, a
/// locked joint, a follower, an unknown name or a repeat are refused naming the line; the spec's
/// `ideal` overrides a table (warned), refuses friction variation on an ideal joint, and the report
/// lists the joint as ideal, outside the modes' comparison.
#[test]
fn ideal_joints_from_the_file_or_the_spec() {
    use armsim_model::JointDrive;
    let (dir, model) = mimic_fixture();
    let original = std::fs::read_to_string(dir.join("actuators.toml")).unwrap();
    // The file's own list, with lift's table taken out.
    let start = original.find("[joints.lift]").unwrap();
    let end = original.find("\n[locked]").unwrap();
    let without_lift = format!(
        "ideal = [\"lift\"]\n{}{}",
        &original[..start],
        &original[end..]
    );
    let file = ActuatorsFile::parse(&without_lift, Path::new("a.toml"), &model).unwrap();
    let lift = model.joint_index("lift").unwrap();
    assert_eq!(file.joints[lift], JointDrive::Ideal);
    assert!(file.drive(lift).is_none() && file.drive(1 - lift).is_some());
    let cases: [(String, &[&str]); 6] = [
        (
            format!("ideal = [\"lift\"]\n{original}"),
            &["a.toml:", "[joints.lift]", "listed in `ideal`"],
        ),
        (
            format!("ideal = [\"finger_left\"]\n{original}"),
            &["a.toml:1", "finger_left", "locked"],
        ),
        (
            format!("ideal = [\"level\"]\n{original}"),
            &["a.toml:1", "`level` mimics `lift`", "make `lift` ideal"],
        ),
        (
            format!("ideal = [\"elbow\"]\n{original}"),
            &["a.toml:1", "no moving joint `elbow`", "yaw, lift"],
        ),
        (
            without_lift.replace("ideal = [\"lift\"]", "ideal = [\"lift\", \"lift\"]"),
            &["a.toml:1", "listed twice"],
        ),
        (
            original[..start].to_string() + &original[end..],
            &["[joints.lift]", "missing", "ideal = [\"lift\"]"],
        ),
    ];
    for (text, expect) in cases {
        let e = ActuatorsFile::parse(&text, Path::new("a.toml"), &model)
            .unwrap_err()
            .to_string();
        assert!(expect.iter().all(|x| e.contains(x)), "{e}");
    }
    // The spec's list overrides the file's table; friction variation on it is refused.
    use armsim_arm::setup::prepare;
    use armsim_arm::spec::ExperimentSpec;
    let root = std::env::current_dir().unwrap();
    let text = |extra: &str| {
        format!(
            "robot = \"{}\"\nengine = \"featherstone\"\nideal = [\"lift\"]\nmodes = [\"none\"]\nrepetitions = 1\n{extra}[trajectory]\n[[trajectory.segments]]\nduration = 1.0\nhold = 1.0\ntargets = {{ yaw = 0.2, lift = 0.2 }}\n[outputs]\ncsv = false\nplots = false\n",
            root.join(dir).display()
        )
    };
    let e = prepare(
        &ExperimentSpec::parse(&text("friction_variation = { lift = 1.2 }\n"), "s.toml").unwrap(),
        "s.toml",
    )
    .map(|_| ())
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("s.toml") && e.contains("friction_variation.lift") && e.contains("ideal"),
        "{e}"
    );
    let spec = ExperimentSpec::parse(&text(""), "s.toml").unwrap();
    let arm = prepare(&spec, "s.toml").unwrap();
    assert!(arm.joints[lift].is_ideal() && arm.joints[1 - lift].is_drive());
    assert!(
        arm.warnings
            .iter()
            .any(|w| w.contains("lift") && w.contains("not used")),
        "{:?}",
        arm.warnings
    );
    let factory = armsim_arm::setup::engine_factory(arm.spec.engine);
    let cancel = std::sync::atomic::AtomicBool::new(false);
    let runs =
        armsim_arm::experiment::run_experiment(&arm, &*factory, &cancel, &|_, _| {}).unwrap();
    let summary = armsim_arm::experiment::summarize(&arm, &runs, 1.0);
    assert!(summary.joints[lift].ideal && summary.joints[lift].drive.is_none());
    let report = armsim_arm::report::report_markdown(&arm, &summary);
    assert!(report.contains("| lift | ideal |"), "{report}");
    assert!(report.contains("Ideal joints, position servos"), "{report}");
}

/// A spec naming a joint the URDF has but that does not move under its own drive (a locked finger,
/// the finger that mimics it, a fixed mount) is told which of these it is, not only that it is no
/// moving joint.
#[test]
fn a_joint_that_is_not_moving_is_said_to_be_locked_mimicking_or_fixed() {
    use armsim_arm::setup::prepare;
    use armsim_arm::spec::ExperimentSpec;
    let root = std::env::current_dir().unwrap();
    for (robot, joint, why) in [
        (
            "gripper_arm",
            "finger_joint1",
            "`finger_joint1` is locked at 0.02",
        ),
        ("gripper_arm", "hand_mount", "`hand_mount` is a fixed joint"),
        ("gripper_arm", "nothing", ""),
        ("mimic_arm", "level", "`level` mimics `lift`"),
    ] {
        let spec = ExperimentSpec::parse(
            &format!(
                "robot = \"{}\"\nengine = \"featherstone\"\nmodes = [\"none\"]\nrepetitions = 1\n[trajectory]\n[[trajectory.segments]]\nduration = 1.0\nhold = 0.5\ntargets = {{ {joint} = 0.01 }}\n",
                root.join("tests/fixtures").join(robot).display(),
            ),
            "s.toml",
        )
        .unwrap();
        let e = prepare(&spec, "s.toml").err().unwrap().to_string();
        assert!(
            e.contains(&format!("no moving joint `{joint}`")) && e.contains(why),
            "{e}"
        );
        if why.is_empty() {
            assert!(!e.contains(" is "), "{e}");
        }
    }
}
