//! Loading URDFs: the bundled robots, the mesh paths, fixed-joint merging, and a corpus of broken
//! files that must each give one line with file:line and the element, never a panic.

use std::path::{Path, PathBuf};

use armsim_model::{load_urdf, parse_urdf, ActuatorsFile, Geometry, LoadOptions, PackagePaths};

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(p)
}

#[test]
fn bundled_robots_load_with_six_dof_and_their_actuators() {
    for name in ["ur5", "puma560"] {
        let urdf = repo(&format!("robots/{name}/robot.urdf"));
        let model = load_urdf(&urdf, &LoadOptions::default()).unwrap();
        assert_eq!(model.dof(), 6, "{name}");
        assert_eq!(model.default_end_effector(), "tool0");
        let act = ActuatorsFile::load(&urdf.with_file_name("actuators.toml"), &model).unwrap();
        assert_eq!(act.joints.len(), 6);
        for l in &model.links {
            for v in &l.visuals {
                assert!(
                    v.color.is_some(),
                    "{name}: visual of {} without colour",
                    l.name
                );
            }
        }
    }
    // The PUMA's published link-3 inertia breaks the triangle inequality: a warning, kept as written.
    let puma = load_urdf(&repo("robots/puma560/robot.urdf"), &LoadOptions::default()).unwrap();
    assert!(puma
        .warnings
        .iter()
        .any(|w| w.element.contains("link3") && w.message.contains("triangle")));
}

fn expect_error(file: &str, line: Option<u32>, element: &str, words: &[&str]) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/broken")
        .join(file);
    let err = load_urdf(&path, &LoadOptions::default()).unwrap_err();
    let text = err.to_string();
    assert!(!text.contains('\n'), "{file}: not one line: {text}");
    assert!(text.contains(file), "{file}: no file name: {text}");
    assert_eq!(err.location.line, line, "{file}: {text}");
    if let Some(l) = line {
        assert!(text.contains(&format!("{file}:{l}:")), "{text}");
    }
    assert!(
        err.element.contains(element),
        "{file}: element {element}: {text}"
    );
    for w in words {
        assert!(text.contains(w), "{file}: expected `{w}` in: {text}");
    }
}

#[test]
fn broken_urdfs_give_one_line_errors_with_file_line_and_element() {
    expect_error(
        "bad_float.urdf",
        Some(5),
        "<origin>",
        &["xyz", "0.1abc", "3 finite numbers"],
    );
    expect_error(
        "missing_parent.urdf",
        Some(4),
        "<joint name=\"j\">",
        &["nowhere", "not defined"],
    );
    expect_error(
        "cycle.urdf",
        Some(3),
        "<link name=\"a\">",
        &["not reachable", "cycle"],
    );
    expect_error(
        "self_loop.urdf",
        Some(3),
        "<joint name=\"j0\">",
        &["itself"],
    );
    expect_error(
        "two_roots.urdf",
        Some(4),
        "<link name=\"stray\">",
        &["several root links"],
    );
    expect_error("xacro_leftover.urdf", Some(2), "xacro", &["xacro"]);
    expect_error("xacro_expr.urdf", Some(3), "xacro", &["${"]);
    expect_error("empty.urdf", Some(1), "file", &["empty"]);
    expect_error(
        "unknown_joint_type.urdf",
        Some(4),
        "<joint name=\"j\">",
        &["unknown joint type `hinge`"],
    );
    expect_error("not_xml.urdf", Some(3), "XML", &["not well-formed"]);
    expect_error(
        "massless_moving_link.urdf",
        Some(3),
        "<link name=\"arm\">",
        &["have mass"],
    );
    expect_error(
        "two_parents.urdf",
        Some(7),
        "<joint name=\"j3\">",
        &["already has the parent joint", "not a tree"],
    );
}

/// A massless link between two joints is a warning (its subtree has mass), not an error.
#[test]
fn massless_virtual_link_with_a_massive_child_is_a_warning() {
    let text = r#"<robot name="r"><link name="base"/><link name="virtual"/>
      <link name="arm"><inertial><origin xyz="0 0 0.5"/><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
      <joint name="jz" type="continuous"><parent link="base"/><child link="virtual"/><axis xyz="0 0 1"/></joint>
      <joint name="jy" type="continuous"><parent link="virtual"/><child link="arm"/><axis xyz="0 1 0"/></joint></robot>"#;
    let model = parse_urdf(text, "v.urdf".as_ref(), &LoadOptions::default()).unwrap();
    assert_eq!(model.dof(), 2);
    assert!(model
        .warnings
        .iter()
        .any(|w| w.message.contains("massless link")));
}

/// A texture without filename breaks urdf-rs; here it is a warning and the element is dropped.
#[test]
fn texture_without_filename_is_a_warning() {
    let text = r#"<robot name="r"><material name="m"><color rgba="1 0 0 1"/><texture/></material>
      <link name="base"><visual><geometry><box size="1 1 1"/></geometry><material name="m"/></visual></link></robot>"#;
    let model = parse_urdf(text, "t.urdf".as_ref(), &LoadOptions::default()).unwrap();
    assert!(model.warnings.iter().any(|w| w.message.contains("texture")));
    assert_eq!(model.links[0].visuals[0].color, Some([1.0, 0.0, 0.0, 1.0]));
}

/// Fixed joints merge their child's mass into the parent body (mass and centre of mass add up), and
/// the order of joints in the file does not change the model.
#[test]
fn fixed_joints_merge_and_joint_order_does_not_matter() {
    let make = |joints: &str| {
        format!(
            r#"<robot name="r"><link name="base"/>
            <link name="a"><inertial><origin xyz="0 0 0.5"/><mass value="2"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
            <link name="tool"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
            <link name="b"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
            {joints}</robot>"#
        )
    };
    let j1 = r#"<joint name="j1" type="continuous"><parent link="base"/><child link="a"/><axis xyz="0 1 0"/></joint>"#;
    let jf = r#"<joint name="f" type="fixed"><parent link="a"/><child link="tool"/><origin xyz="0 0 1"/></joint>"#;
    let j2 = r#"<joint name="j2" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0 0 1"/><axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="5" velocity="2"/></joint>"#;
    let a = parse_urdf(
        &make(&format!("{j1}{jf}{j2}")),
        "a.urdf".as_ref(),
        &LoadOptions::default(),
    )
    .unwrap();
    let b = parse_urdf(
        &make(&format!("{j2}{jf}{j1}")),
        "a.urdf".as_ref(),
        &LoadOptions::default(),
    )
    .unwrap();
    assert_eq!(a.dof(), 2);
    assert_eq!(a.joints, b.joints);
    assert_eq!(a.bodies, b.bodies);
    let body = &a.bodies[0];
    assert!((body.mass.mass - 3.0).abs() < 1e-15);
    // Centre of mass: (2·0.5 + 1·1)/3 along z.
    assert!(
        (body.mass.com.z - 2.0 / 3.0).abs() < 1e-15,
        "{:?}",
        body.mass
    );
    let tool = &a.links[a.link_index("tool").unwrap()];
    assert_eq!(tool.body, Some(0));
    assert!((tool.body_from_link.translation.vector.z - 1.0).abs() < 1e-15);
    assert_eq!(a.fixed_joints, ["f"]);
}

#[test]
fn package_meshes_resolve_through_package_path_and_missing_ones_warn() {
    let dir = tempfile::tempdir().unwrap();
    let pkg = dir.path().join("my_robot_description");
    std::fs::create_dir_all(pkg.join("meshes")).unwrap();
    std::fs::write(pkg.join("meshes/arm.stl"), "solid x\nendsolid x\n").unwrap();
    let urdf = dir.path().join("elsewhere/robot.urdf");
    std::fs::create_dir_all(urdf.parent().unwrap()).unwrap();
    let text = r#"<robot name="r"><link name="base"><visual><geometry><mesh filename="package://my_robot_description/meshes/arm.stl" scale="2 2 2"/></geometry></visual>
      <visual><geometry><mesh filename="package://my_robot_description/meshes/missing.dae"/></geometry></visual></link></robot>"#;
    let opts = LoadOptions {
        package_paths: PackagePaths {
            explicit: vec![("my_robot_description".into(), pkg.clone())],
            ros_package_path: vec![],
            fallback: vec![],
        },
        ..Default::default()
    };
    let model = parse_urdf(text, &urdf, &opts).unwrap();
    match &model.links[0].visuals[0].geometry {
        Geometry::Mesh { path, scale, .. } => {
            assert_eq!(path.as_deref(), Some(pkg.join("meshes/arm.stl").as_path()));
            assert_eq!(scale.x, 2.0);
        }
        g => panic!("{g:?}"),
    }
    assert!(model
        .warnings
        .iter()
        .any(|w| w.message.contains("missing.dae") && w.message.contains("not found")));
    // Without the flag the URDF's folders are searched: the package sits beside `elsewhere/`.
    let model = parse_urdf(text, &urdf, &LoadOptions::default()).unwrap();
    assert_eq!(model.warnings.len(), 1);
    // Moved away, nothing finds it.
    let lonely = tempfile::tempdir().unwrap();
    let model = parse_urdf(
        text,
        &lonely.path().join("robot.urdf"),
        &LoadOptions::default(),
    )
    .unwrap();
    assert_eq!(model.warnings.len(), 2);
}

#[test]
fn actuators_file_errors_name_the_joint_and_the_field() {
    let urdf = repo("robots/ur5/robot.urdf");
    let model = load_urdf(&urdf, &LoadOptions::default()).unwrap();
    let good = std::fs::read_to_string(urdf.with_file_name("actuators.toml")).unwrap();
    let path = Path::new("act.toml");
    let bad = good.replace("[joints.elbow_joint]", "[joints.elbow]");
    let e = ActuatorsFile::parse(&bad, path, &model)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("act.toml:") && e.contains("elbow") && e.contains("no moving joint"),
        "{e}"
    );
    let bad = good.replacen("rotor_inertia = 0.0004", "rotor_inertia = -1", 1);
    let e = ActuatorsFile::parse(&bad, path, &model)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("shoulder_pan_joint") && e.contains("rotor_inertia"),
        "{e}"
    );
    let bad = good.replacen("\nkp = 5\n", "\nkp = 5\nbogus = 2\n", 1);
    let e = ActuatorsFile::parse(&bad, path, &model)
        .unwrap_err()
        .to_string();
    assert!(e.contains("bogus"), "{e}");
    let start = good.find("[joints.wrist_3_joint]").unwrap();
    let e = ActuatorsFile::parse(&good[..start], path, &model)
        .unwrap_err()
        .to_string();
    assert!(e.contains("wrist_3_joint") && e.contains("missing"), "{e}");
    // The drive models of issue 29: each bad key named with its joint.
    let cases = [
        (
            "[joints.elbow_joint.compliance]\nstiffness = [6.7e4, 1.1e5, 1.2e5]\nlimit_torques = [108.0, 29.0]\n",
            "compliance.limit_torques[1]",
        ),
        (
            "[joints.elbow_joint.compliance]\nlost_motion = -1e-4\n",
            "compliance.lost_motion",
        ),
        ("[joints.elbow_joint.lugre]\nsigma0 = 0.0\n", "lugre.sigma0"),
        (
            "[joints.elbow_joint.stribeck]\nstatic_friction = 0.1\n",
            "stribeck.static_friction",
        ),
    ];
    for (table, field) in cases {
        let bad = format!("{good}\n{table}");
        let e = ActuatorsFile::parse(&bad, path, &model)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("elbow_joint") && e.contains(field),
            "{field}: {e}"
        );
    }
    // An unknown key is named with its line.
    let bad =
        format!("{good}\n[joints.elbow_joint.compliance]\nhysteresis = 1e-4\nbacklash = 1e-4\n");
    let e = ActuatorsFile::parse(&bad, path, &model)
        .unwrap_err()
        .to_string();
    let line = bad.lines().count();
    assert!(
        e.contains(&format!("act.toml:{line}")) && e.contains("backlash"),
        "{e}"
    );
    let bad = good.replacen(
        "\nrotor_inertia = 0.0005\n",
        "\nrotor_inertia = 0.0005\nfriction_law = \"coulomb\"\n",
        1,
    );
    let e = ActuatorsFile::parse(&bad, path, &model)
        .unwrap_err()
        .to_string();
    assert!(e.contains("coulomb") && e.contains("gomes_rosa"), "{e}");
}

/// Regression (issue 10, hole 4): a filename-less `<texture>` nested inside another sliced
/// overlapping ranges and panicked; both are now cut as one.
#[test]
fn nested_textures_without_filename_load_with_warnings() {
    let text = r#"<robot name="r"><link name="a"><visual><geometry><box size="1 1 1"/></geometry>
      <material name="m"><texture><texture/></texture></material></visual>
      <inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
      </link></robot>"#;
    let model = parse_urdf(text, "n.urdf".as_ref(), &LoadOptions::default()).unwrap();
    assert_eq!(model.warnings.len(), 2, "{:?}", model.warnings);
}

/// Regression (issue 10, hole 4): 20,000 nested elements overflowed the stack and aborted; they are
/// refused in one line naming the file and the line where the nesting passes the limit.
#[test]
fn pathologically_deep_nesting_is_refused_not_a_stack_overflow() {
    let deep = 20_000;
    let text = format!(
        "<robot name=\"r\">\n<link name=\"a\"/>\n{}{}</robot>",
        "<x>".repeat(deep),
        "</x>".repeat(deep)
    );
    let e = parse_urdf(&text, "deep.urdf".as_ref(), &LoadOptions::default()).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("deep.urdf:3") && msg.contains("nested deeper than 256"),
        "{msg}"
    );
    // A real URDF's depth (6) with comments and quoted '>' passes the scan.
    let ok = "<robot name=\"r\"><!-- <a><b><c> --><link name=\"a\"><visual><origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>\
              <geometry><box size=\"1 1 1\"/></geometry></visual>\
              <inertial><mass value=\"1\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link></robot>";
    parse_urdf(ok, "ok.urdf".as_ref(), &LoadOptions::default()).unwrap();
}

/// What Pinocchio loads and only a strict reader would refuse loads here, each with a warning naming
/// the line: an XML declaration after a blank line, a four-number mesh scale (the first three used),
/// pybullet's `<plane>` and `<cdf>` geometries (their visual or collision dropped), a `<material>`
/// inside `<geometry>` (read as the visual's), a second `<axis>` (the first used), `lower > upper`
/// (swapped), a `<mimic>` of a joint that is not there (independent).
#[test]
fn published_quirks_load_with_warnings() {
    let inertial = r#"<inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>"#;
    let text = format!(
        r#"
<?xml version="1.0"?>
<robot name="quirks">
  <link name="base"><collision><geometry><plane normal="0 0 1"/></geometry></collision></link>
  <link name="a">{inertial}
    <visual><geometry><box size="1 1 1"/><material name="red"><color rgba="1 0 0 1"/></material></geometry></visual>
    <visual><geometry><mesh filename="none.stl" scale="2 2 2 1"/></geometry></visual>
    <collision><geometry><cdf filename="x.cdf"/></geometry></collision>
  </link>
  <link name="b">{inertial}</link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/><axis xyz="0 1 0"/>
    <limit lower="1" upper="-1" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/><mimic joint="gone"/></joint>
</robot>
"#
    );
    let m = parse_urdf(&text, Path::new("quirks.urdf"), &LoadOptions::default()).unwrap();
    let warnings: Vec<String> = m.warnings.iter().map(|w| w.to_string()).collect();
    let has = |words: &[&str]| {
        assert!(
            warnings.iter().any(|w| words.iter().all(|x| w.contains(x))),
            "no warning with {words:?} in {warnings:#?}"
        )
    };
    has(&["quirks.urdf:2", "XML declaration"]);
    has(&["<plane>", "collision is ignored"]);
    has(&["<cdf>", "collision is ignored"]);
    has(&["<material> inside <geometry>"]);
    has(&["four numbers"]);
    has(&["second <axis>"]);
    has(&["j1", "lower = 1 > upper = -1"]);
    has(&["j2", "no joint `gone`"]);
    assert_eq!(m.dof(), 2);
    let j1 = &m.joints[0];
    assert_eq!((j1.lower, j1.upper), (-1.0, 1.0));
    assert_eq!(j1.axis.into_inner(), nalgebra::Vector3::z());
    let a = &m.links[m.link_index("a").unwrap()];
    assert_eq!(a.visuals.len(), 2);
    assert_eq!(a.visuals[0].color, Some([1.0, 0.0, 0.0, 1.0]));
    assert!(a.collisions.is_empty());
    match &a.visuals[1].geometry {
        Geometry::Mesh { scale, .. } => assert_eq!(*scale, nalgebra::Vector3::new(2.0, 2.0, 2.0)),
        g => panic!("{g:?}"),
    }
}

/// Every URDF of the `pybullet` and `example-robot-data` PyPI packages, where they are installed
/// (`ARMSIM_URDF_CORPUS` = folders separated by `:`; skipped otherwise, as in CI): none panics, and the
/// count that loads is printed (README gives it). With `ARMSIM_URDF_CORPUS_MIN` set, at least that
/// many must load.
#[test]
fn published_urdf_corpus_loads() {
    let Some(dirs) = std::env::var_os("ARMSIM_URDF_CORPUS") else {
        eprintln!("ARMSIM_URDF_CORPUS not set: skipped");
        return;
    };
    let mut files = Vec::new();
    let mut stack: Vec<PathBuf> = std::env::split_paths(&dirs).collect();
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "urdf") {
                files.push(p);
            }
        }
    }
    files.sort();
    let mut failed = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap_or_default();
        let r = std::panic::catch_unwind(|| parse_urdf(&text, f, &LoadOptions::default()));
        match r {
            Ok(Ok(_)) => {}
            Ok(Err(e)) => failed.push(format!("{e}")),
            Err(_) => panic!("{}: panicked", f.display()),
        }
    }
    eprintln!(
        "{} of {} URDFs load; refused:",
        files.len() - failed.len(),
        files.len()
    );
    for f in &failed {
        eprintln!("  {f}");
    }
    if let Some(min) = std::env::var("ARMSIM_URDF_CORPUS_MIN")
        .ok()
        .and_then(|v| v.parse::<usize>().ok())
    {
        assert!(
            files.len() - failed.len() >= min,
            "{} < {min}",
            files.len() - failed.len()
        );
    }
}

/// A moving link with no mass in its subtree is refused for dynamics (above) but only warned
/// about for a model that is only drawn (`LoadOptions::drawn_only`, `armsim snapshot`): a published
/// gripper's fingers often have no `<inertial>`.
#[test]
fn a_massless_moving_leaf_is_drawn_with_a_warning() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/broken/massless_moving_link.urdf");
    assert!(load_urdf(&path, &LoadOptions::default()).is_err());
    let options = LoadOptions {
        drawn_only: true,
        ..Default::default()
    };
    let model = load_urdf(&path, &options).unwrap();
    assert_eq!(model.dof(), 1);
    let w = model
        .warnings
        .iter()
        .find(|w| w.message.contains("could not be simulated"))
        .expect("a warning");
    assert!(w.to_string().contains("<link name=\"arm\">"), "{w}");
}
