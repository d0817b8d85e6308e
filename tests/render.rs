//! The headless renderer: golden images, a silhouette that turns with joint 1, meshes in three
//! formats behind `package://`, a 300-frame MP4 read back box by box, and no partial MP4 on an
//! interrupt. Needs a wgpu adapter: Mesa's lavapipe/llvmpipe on machines without a GPU (CI
//! installs them).

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use armsim_model::{load_urdf, LoadOptions, PackagePaths, RobotModel};
use armsim_render::video::EncoderKind;
use armsim_render::{
    render_comparison, render_recording, snapshot, CameraSpec, Gpu, Image, MovieJob, Recording,
    RenderError, RenderOptions,
};

fn gpu() -> Arc<Gpu> {
    Arc::new(armsim_render::open().expect("a wgpu adapter (install Mesa's drivers)"))
}

fn ur5() -> RobotModel {
    load_urdf(Path::new("robots/ur5/robot.urdf"), &LoadOptions::default()).unwrap()
}

const HOME: [f64; 6] = [0.0, -0.8, 1.2, -1.0, -std::f64::consts::FRAC_PI_2, 0.0];
const FOLDED: [f64; 6] = [0.9, -1.6, 2.2, -2.0, 1.0, 0.6];

fn small(shadows: bool, grid: bool) -> RenderOptions {
    RenderOptions {
        width: 256,
        height: 192,
        shadows,
        grid,
        // The goldens are 4× MSAA on lavapipe (GL has none: the smoothing pass stands in).
        antialias: armsim_render::Antialias::Msaa4,
        ..Default::default()
    }
}

/// The smoothing pass (`--aa smooth`, the default on a software rasteriser) moves a one-sample
/// frame toward the 4× MSAA frame where they differ: over the pixels where one sample and 4×
/// MSAA differ by more than 24 levels (summed over RGB), the mean distance to the MSAA frame falls
/// to at most ¾ of the one-sample frame's (measured: 84 → 44 levels at 640×480, so about half),
/// and it changes no pixel of the flat sky. Like MSAA it leaves the ground's own contrast (grid
/// lines, shadow edges) alone: of the pixels where one sample already equals 4× MSAA, it changes
/// under 2.5% (a margin between the 1.3% measured at this pose and the 5.3% of a pass that
/// smooths the ground too). Where the
/// adapter has no MSAA (GL), nothing to compare.
#[test]
fn the_smoothing_pass_moves_edges_toward_4x_msaa() {
    use armsim_render::{Antialias, EdgeSmoothing, Renderer};
    let gpu = gpu();
    let model = ur5();
    let look = |antialias| RenderOptions {
        width: 320,
        height: 240,
        antialias,
        ..Default::default()
    };
    let scene = armsim_render::RobotScene::new(&model).unwrap();
    let mut ws = scene.workspace();
    let mut poses = Vec::new();
    scene.pose(&mut ws, &HOME, &mut poses);
    let stage = Renderer::stage_for(&scene, &poses);
    let msaa = Renderer::new(gpu.clone(), &scene, look(Antialias::Msaa4), stage).unwrap();
    if msaa.edge_smoothing() != EdgeSmoothing::Msaa4 {
        eprintln!(
            "no 4x MSAA on {}: skipped",
            armsim_render::describe(&gpu.info)
        );
        return;
    }
    let shot = |aa| snapshot(gpu.clone(), &model, &HOME, &CameraSpec::default(), look(aa)).unwrap();
    let (off, smooth, reference) = (
        shot(Antialias::Off),
        shot(Antialias::Smooth),
        shot(Antialias::Msaa4),
    );
    let dist = |a: &Image, b: &Image, i: usize| -> i32 {
        (0..3)
            .map(|k| (a.rgba[4 * i + k] as i32 - b.rgba[4 * i + k] as i32).abs())
            .sum()
    };
    let n = (off.width * off.height) as usize;
    let edges: Vec<usize> = (0..n).filter(|&i| dist(&off, &reference, i) > 24).collect();
    let mean = |img: &Image| {
        edges
            .iter()
            .map(|&i| dist(img, &reference, i) as f64)
            .sum::<f64>()
            / edges.len() as f64
    };
    let (before, after) = (mean(&off), mean(&smooth));
    eprintln!(
        "{} edge pixels: one sample {before:.1} levels from 4x MSAA, smoothed {after:.1}",
        edges.len()
    );
    assert!(edges.len() > 200, "{} edge pixels", edges.len());
    assert!(after <= 0.75 * before, "{after:.1} vs {before:.1}");
    assert_eq!(smooth.pixel(2, 2), off.pixel(2, 2));
    let agreeing: Vec<usize> = (0..n).filter(|&i| dist(&off, &reference, i) == 0).collect();
    let moved = agreeing
        .iter()
        .filter(|&&i| dist(&smooth, &off, i) > 0)
        .count();
    let share = moved as f64 / agreeing.len() as f64;
    eprintln!(
        "{moved} of the {} pixels where one sample equals 4x MSAA changed by smoothing",
        agreeing.len()
    );
    assert!(share < 0.025, "{:.1}% changed", 100.0 * share);
    assert!(smooth.rgba.chunks(4).all(|p| p[3] == 255), "not opaque");
}

/// Golden images: rendered by this renderer on Mesa's lavapipe (Vulkan, 4× MSAA) and committed;
/// `ARMSIM_BLESS=1` rewrites them. Tolerance: a mean absolute error of 1.5 levels of 255 per
/// channel. A lavapipe of another Mesa version moves anti-aliased edge pixels and shadow-map
/// texels by a level or two on a few percent of the image (≈ 0.1-0.5 mean); a joint off by 2°
/// already gives ≈ 2 (checked below), and the other golden pose gives > 10.
#[test]
fn golden_images_of_two_poses() {
    let gpu = gpu();
    let model = ur5();
    let poses = [("ur5_home", HOME), ("ur5_folded", FOLDED)];
    let mut renders = Vec::new();
    for (name, q) in &poses {
        let img = snapshot(
            gpu.clone(),
            &model,
            q,
            &CameraSpec::default(),
            small(true, true),
        )
        .unwrap();
        let path = PathBuf::from(format!("tests/golden/{name}.png"));
        if std::env::var("ARMSIM_BLESS").is_ok() {
            img.write_png(&path).unwrap();
        }
        let golden = Image::read_png(&path).unwrap();
        let err = img.mean_abs_error(&golden).unwrap();
        eprintln!(
            "{name}: mean abs error {err:.3} on {}",
            armsim_render::describe(&gpu.info)
        );
        assert!(err <= 1.5, "{name}: mean abs error {err:.3} > 1.5 levels");
        renders.push((img, golden));
    }
    // The same inputs give the same bytes (a second renderer, the same device).
    let again = snapshot(
        gpu.clone(),
        &model,
        &HOME,
        &CameraSpec::default(),
        small(true, true),
    )
    .unwrap();
    assert!(again == renders[0].0, "two renders of one pose differ");
    // The tolerance discriminates: the other pose, and a 2° nudge of the shoulder, fail it.
    let cross = renders[0].0.mean_abs_error(&renders[1].1).unwrap();
    assert!(cross > 10.0, "home vs folded golden: {cross}");
    let mut nudged = HOME;
    nudged[1] += 2f64.to_radians();
    let img = snapshot(
        gpu,
        &model,
        &nudged,
        &CameraSpec::default(),
        small(true, true),
    )
    .unwrap();
    let off = img.mean_abs_error(&renders[0].1).unwrap();
    eprintln!("home vs folded golden {cross:.2}; shoulder +2 deg vs home golden {off:.2}");
    assert!(off > 1.5, "2 degrees off still within tolerance: {off}");
}

/// The same scene through wgpu's GL backend (llvmpipe; one sample, edges smoothed by the
/// post-process pass that stands in for 4× MSAA there): within 3 levels of the Vulkan golden
/// (different anti-aliasing alone moves the mean by ≈ 0.5). The smoothing pass changes edge pixels
/// only: between 0.5% and 15% of the frame differs from the one-sample frame, flat sky does not.
#[test]
fn gl_backend_renders_the_same_scene() {
    let gl = match armsim_render::open_with(armsim_render::Backends::GL) {
        Ok(g) => Arc::new(g),
        Err(e) => panic!("no GL adapter: {e}"),
    };
    let model = ur5();
    let img = snapshot(
        gl.clone(),
        &model,
        &HOME,
        &CameraSpec::default(),
        small(true, true),
    )
    .unwrap();
    let golden = Image::read_png(Path::new("tests/golden/ur5_home.png")).unwrap();
    let err = img.mean_abs_error(&golden).unwrap();
    eprintln!("GL vs golden: {err:.3}");
    assert!(err <= 3.0, "GL vs golden: {err:.3}");
    let one = RenderOptions {
        antialias: armsim_render::Antialias::Off,
        ..small(true, true)
    };
    let raw = snapshot(gl, &model, &HOME, &CameraSpec::default(), one).unwrap();
    let changed = img
        .rgba
        .chunks(4)
        .zip(raw.rgba.chunks(4))
        .filter(|(a, b)| a != b)
        .count() as f64
        / (img.width * img.height) as f64;
    eprintln!("GL smoothing changed {:.2}% of the pixels", 100.0 * changed);
    assert!(changed > 0.005 && changed < 0.15, "{changed}");
    assert_eq!(img.pixel(2, 2), raw.pixel(2, 2));
}

fn mask(img: &Image, background: [u8; 4]) -> Vec<bool> {
    img.rgba
        .chunks(4)
        .map(|p| {
            (0..3)
                .map(|k| (p[k] as i32 - background[k] as i32).abs())
                .sum::<i32>()
                > 24
        })
        .collect()
}

/// `m` (a `side`×`side` mask) grown by one pixel in each of the 8 directions.
fn dilate(m: &[bool], side: usize) -> Vec<bool> {
    (0..m.len())
        .map(|i| {
            let (x, y) = ((i % side) as i64, (i / side) as i64);
            (-1..=1).any(|dy| {
                (-1..=1).any(|dx| {
                    let (u, v) = (x + dx, y + dy);
                    (0..side as i64).contains(&u)
                        && (0..side as i64).contains(&v)
                        && m[(v * side as i64 + u) as usize]
                })
            })
        })
        .collect()
}

fn iou(a: &[bool], b: &[bool]) -> f64 {
    let inter = a.iter().zip(b).filter(|(x, y)| **x && **y).count() as f64;
    let union = a.iter().zip(b).filter(|(x, y)| **x || **y).count() as f64;
    inter / union
}

/// Seen from straight above along joint 1's axis (the world z through the base origin), turning
/// joint 1 by +90° turns the silhouette by +90° about the image centre: with the camera on the
/// axis the perspective projection commutes with that rotation, so the masks agree up to edge
/// pixels (IoU > 0.93), while the unturned silhouettes do not (IoU < 0.6).
/// The UR5 seen from above down joint 1's axis, `n`×`n`, no shadows or grid; a pose and the same
/// pose with joint 1 turned by +90°.
fn top_down(n: u32) -> (CameraSpec, RenderOptions, [f64; 6], [f64; 6]) {
    let camera = CameraSpec {
        eye: Some([0.0, 0.0, 2.2]),
        target: Some([0.0, 0.0, 0.0]),
        fov_deg: Some(50.0),
        ..Default::default()
    };
    let opts = RenderOptions {
        width: n,
        height: n,
        ..small(false, false)
    };
    let q_a = [0.0, -0.4, 0.9, -1.0, -std::f64::consts::FRAC_PI_2, 0.0];
    let mut q_b = q_a;
    q_b[0] += std::f64::consts::FRAC_PI_2;
    (camera, opts, q_a, q_b)
}

#[test]
fn turning_joint_1_by_90_degrees_turns_the_silhouette() {
    let gpu = gpu();
    let model = ur5();
    let n = 240u32;
    let (camera, opts, q_a, q_b) = top_down(n);
    let a = snapshot(gpu.clone(), &model, &q_a, &camera, opts).unwrap();
    let b = snapshot(gpu, &model, &q_b, &camera, opts).unwrap();
    let bg = a.pixel(0, 0);
    let (ma, mb) = (mask(&a, bg), mask(&b, bg));
    let filled = ma.iter().filter(|x| **x).count();
    assert!(filled > 1500, "the arm covers only {filled} pixels");
    // Image right = world +x, image up = world +y; rotating the world by +90° about z maps
    // pixel (row, col) of B to (col, n-1-row) of A.
    let n = n as usize;
    let rotated: Vec<bool> = (0..n * n)
        .map(|i| {
            let (row, col) = (i / n, i % n);
            ma[col * n + (n - 1 - row)]
        })
        .collect();
    let turned = iou(&rotated, &mb);
    let unturned = iou(&ma, &mb);
    eprintln!("silhouette IoU turned {turned:.4}, unturned {unturned:.4}, {filled} px");
    assert!(turned > 0.93, "IoU after turning the mask: {turned}");
    assert!(unturned < 0.6, "IoU of the unturned masks: {unturned}");
}

// A 0.2 m cube, 12 outward triangles, in each format.
fn cube_triangles() -> Vec<[[f32; 3]; 3]> {
    let h = 0.1f32;
    let c = |i: u32| {
        [
            if i & 1 == 0 { -h } else { h },
            if i & 2 == 0 { -h } else { h },
            if i & 4 == 0 { -h } else { h },
        ]
    };
    // Faces as corner indices, counter-clockwise seen from outside.
    let quads = [
        [1, 3, 7, 5],
        [0, 4, 6, 2],
        [2, 6, 7, 3],
        [0, 1, 5, 4],
        [4, 5, 7, 6],
        [0, 2, 3, 1],
    ];
    quads
        .iter()
        .flat_map(|q| [[c(q[0]), c(q[1]), c(q[2])], [c(q[0]), c(q[2]), c(q[3])]])
        .collect()
}

fn normal(t: &[[f32; 3]; 3]) -> [f32; 3] {
    let u = [t[1][0] - t[0][0], t[1][1] - t[0][1], t[1][2] - t[0][2]];
    let v = [t[2][0] - t[0][0], t[2][1] - t[0][1], t[2][2] - t[0][2]];
    let n = [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ];
    let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    [n[0] / l, n[1] / l, n[2] / l]
}

fn write_stl(path: &Path) {
    let tris = cube_triangles();
    let mut b = vec![0u8; 80];
    b.extend_from_slice(&(tris.len() as u32).to_le_bytes());
    for t in &tris {
        for x in normal(t).iter().chain(t.iter().flatten()) {
            b.extend_from_slice(&x.to_le_bytes());
        }
        b.extend_from_slice(&[0, 0]);
    }
    std::fs::write(path, b).unwrap();
}

fn write_obj(path: &Path) {
    let mut s = String::from("# cube\n");
    let tris = cube_triangles();
    for t in &tris {
        for v in t {
            s += &format!("v {} {} {}\n", v[0], v[1], v[2]);
        }
    }
    for i in 0..tris.len() {
        s += &format!("f {} {} {}\n", 3 * i + 1, 3 * i + 2, 3 * i + 3);
    }
    std::fs::write(path, s).unwrap();
}

/// COLLADA with one material whose diffuse colour is `rgb` (the mesh's own colour wins over the
/// URDF's).
fn write_dae(path: &Path, rgb: [f32; 3]) {
    let tris = cube_triangles();
    let pos: Vec<String> = tris
        .iter()
        .flatten()
        .flatten()
        .map(|x| x.to_string())
        .collect();
    let idx: Vec<String> = (0..tris.len() * 3).map(|i| i.to_string()).collect();
    let s = format!(
        r##"<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="meter" meter="1"/><up_axis>Z_UP</up_axis></asset>
  <library_effects><effect id="red-fx"><profile_COMMON><technique sid="common"><phong>
    <diffuse><color>{r} {g} {b} 1</color></diffuse>
  </phong></technique></profile_COMMON></effect></library_effects>
  <library_materials><material id="red" name="red"><instance_effect url="#red-fx"/></material></library_materials>
  <library_geometries><geometry id="cube" name="cube"><mesh>
    <source id="cube-pos"><float_array id="cube-pos-array" count="{np}">{pos}</float_array>
      <technique_common><accessor source="#cube-pos-array" count="{nv}" stride="3">
        <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
      </accessor></technique_common></source>
    <vertices id="cube-vtx"><input semantic="POSITION" source="#cube-pos"/></vertices>
    <triangles material="mat" count="{nt}"><input semantic="VERTEX" source="#cube-vtx" offset="0"/><p>{idx}</p></triangles>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="scene"><node id="n" name="n">
    <instance_geometry url="#cube"><bind_material><technique_common>
      <instance_material symbol="mat" target="#red"/>
    </technique_common></bind_material></instance_geometry>
  </node></visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#scene"/></scene>
</COLLADA>
"##,
        r = rgb[0],
        g = rgb[1],
        b = rgb[2],
        np = pos.len(),
        pos = pos.join(" "),
        nv = tris.len() * 3,
        nt = tris.len(),
        idx = idx.join(" ")
    );
    std::fs::write(path, s).unwrap();
}

/// A two-link robot whose base shows `geometry` (with `rgba` as its URDF colour), and a small
/// sphere on a revolute joint.
fn urdf(geometry: &str, rgba: &str) -> String {
    format!(
        r#"<?xml version="1.0"?>
<robot name="cube">
  <link name="base">
    <inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.1" rpy="0 0 0.3"/><geometry>{geometry}</geometry>
      <material name="m"><color rgba="{rgba}"/></material></visual>
  </link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="tip"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
  <link name="tip">
    <inertial><mass value="0.1"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><sphere radius="0.05"/></geometry></visual>
  </link>
</robot>
"#
    )
}

/// Meshes behind `package://` in STL, OBJ and COLLADA, loaded through mesh-loader with a scale,
/// render like the `<box>` primitive of the same size (mean error < 1 level: the same triangles,
/// the same normals); the COLLADA file's own red material shows instead of the URDF's grey.
#[test]
fn stl_obj_and_dae_meshes_behind_package_uris_render_like_the_box() {
    let dir = tempfile::tempdir().unwrap();
    let pkg = dir.path().join("cubepkg");
    std::fs::create_dir_all(pkg.join("meshes")).unwrap();
    write_stl(&pkg.join("meshes/cube.stl"));
    write_obj(&pkg.join("meshes/cube.obj"));
    write_dae(&pkg.join("meshes/cube.dae"), [0.8, 0.1, 0.1]);
    let gpu = gpu();
    let camera = CameraSpec {
        eye: Some([0.7, -0.5, 0.6]),
        target: Some([0.0, 0.0, 0.15]),
        ..Default::default()
    };
    let grey = "0.6 0.6 0.62 1";
    let red = "0.8 0.1 0.1 1";
    let render = |name: &str, text: String| {
        let path = dir.path().join(format!("{name}.urdf"));
        std::fs::write(&path, text).unwrap();
        let options = LoadOptions {
            package_paths: PackagePaths::from_flags_and_env(&[(
                "cubepkg".to_string(),
                pkg.clone(),
            )]),
            ..Default::default()
        };
        let model = load_urdf(&path, &options).unwrap();
        snapshot(gpu.clone(), &model, &[0.4], &camera, small(true, true)).unwrap()
    };
    let box_grey = render("box", urdf(r#"<box size="0.2 0.2 0.2"/>"#, grey));
    let box_red = render("boxr", urdf(r#"<box size="0.2 0.2 0.2"/>"#, red));
    // Scaled meshes: the files hold a 0.2 m cube; scale 1.5 x 1 x 0.5 against the same box.
    let scaled_box = render("boxs", urdf(r#"<box size="0.3 0.2 0.1"/>"#, grey));
    for (file, reference) in [
        ("cube.stl", &box_grey),
        ("cube.obj", &box_grey),
        ("cube.dae", &box_red),
    ] {
        let img = render(
            file,
            urdf(
                &format!(r#"<mesh filename="package://cubepkg/meshes/{file}"/>"#),
                grey,
            ),
        );
        let err = img.mean_abs_error(reference).unwrap();
        assert!(err < 1.0, "{file}: {err:.3} from the box");
        let other = img.mean_abs_error(&scaled_box).unwrap();
        eprintln!("{file}: {err:.3} from its box, {other:.3} from the other box");
        assert!(
            other > 2.0,
            "{file}: the test cannot tell a different box ({other:.3})"
        );
    }
    let scaled = render(
        "stl_scaled",
        urdf(
            r#"<mesh filename="package://cubepkg/meshes/cube.stl" scale="1.5 1 0.5"/>"#,
            grey,
        ),
    );
    let err = scaled.mean_abs_error(&scaled_box).unwrap();
    assert!(
        err < 1.0,
        "scaled STL: {err:.3} from the 0.3 x 0.2 x 0.1 box"
    );
    // A mesh the URDF names that does not exist: the model loads (with a warning), the render
    // stops with the link and the URI named.
    let path = dir.path().join("missing.urdf");
    std::fs::write(
        &path,
        urdf(
            r#"<mesh filename="package://cubepkg/meshes/gone.stl"/>"#,
            grey,
        ),
    )
    .unwrap();
    let model = load_urdf(
        &path,
        &LoadOptions {
            package_paths: PackagePaths::from_flags_and_env(&[(
                "cubepkg".to_string(),
                pkg.clone(),
            )]),
            ..Default::default()
        },
    )
    .unwrap();
    let e = snapshot(gpu, &model, &[0.0], &camera, small(true, true))
        .unwrap_err()
        .to_string();
    assert!(e.contains("`base`") && e.contains("gone.stl"), "{e}");
}

/// Reads MP4 boxes: (type, payload) at one level.
fn boxes(data: &[u8]) -> Vec<(String, &[u8])> {
    let mut out = Vec::new();
    let mut i = 0;
    while i + 8 <= data.len() {
        let size = u32::from_be_bytes(data[i..i + 4].try_into().unwrap()) as usize;
        let kind = String::from_utf8_lossy(&data[i + 4..i + 8]).into_owned();
        assert!(
            size >= 8 && i + size <= data.len(),
            "box {kind} of size {size} overruns"
        );
        out.push((kind, &data[i + 8..i + size]));
        i += size;
    }
    assert_eq!(i, data.len(), "trailing bytes after the last box");
    out
}

fn child<'a>(data: &'a [u8], path: &[&str]) -> &'a [u8] {
    let mut cur = data;
    for name in path {
        cur = boxes(cur)
            .into_iter()
            .find(|(k, _)| k == name)
            .unwrap_or_else(|| panic!("no {name} box"))
            .1;
    }
    cur
}

fn recording_10s(dir: &Path) -> PathBuf {
    // 10 s at 100 Hz, joint 1 swinging: what `armsim run` writes (t_s and JOINT.q_rad columns).
    swinging(dir, "nn_fuzzy", 1000, 0.6, true)
}

/// A 10 s recording at 30 fps gives an MP4 of 300 H.264 frames at the asked size: ftyp, then
/// moov (before mdat: fast start) with one avc1 track whose sample table lists 300 samples and a
/// 10 s duration; ffprobe, when present, agrees.
#[test]
fn a_10_s_run_at_30_fps_is_an_mp4_with_300_frames() {
    let dir = tempfile::tempdir().unwrap();
    let recording = Recording::read(&recording_10s(dir.path())).unwrap();
    let mp4 = dir.path().join("video.mp4");
    let frames = dir.path().join("frames");
    let job = MovieJob {
        mp4: Some(mp4.clone()),
        frames_dir: Some(frames.clone()),
        caption: Some("nn_fuzzy   repetition 1".into()),
        ..bare_job(160, 120, 30.0)
    };
    let stats = render_recording(
        gpu(),
        &ur5(),
        &recording,
        &job,
        &AtomicBool::new(false),
        &|_, _| {},
    )
    .unwrap();
    assert_eq!(stats.video.frames, 300);
    let data = std::fs::read(&mp4).unwrap();
    let top: Vec<String> = boxes(&data).into_iter().map(|(k, _)| k).collect();
    assert_eq!(top.first().map(String::as_str), Some("ftyp"), "{top:?}");
    let moov = top.iter().position(|k| k == "moov").expect("moov");
    let mdat = top.iter().position(|k| k == "mdat").expect("mdat");
    assert!(moov < mdat, "moov after mdat: {top:?}");
    let moov_box = child(&data, &["moov"]);
    let traks: Vec<_> = boxes(moov_box)
        .into_iter()
        .filter(|(k, _)| k == "trak")
        .collect();
    assert_eq!(traks.len(), 1);
    let trak = traks[0].1;
    // tkhd (version 0): width and height are the last two 16.16 fields.
    let tkhd = child(trak, &["tkhd"]);
    let w = u32::from_be_bytes(tkhd[tkhd.len() - 8..tkhd.len() - 4].try_into().unwrap()) >> 16;
    let h = u32::from_be_bytes(tkhd[tkhd.len() - 4..].try_into().unwrap()) >> 16;
    assert_eq!((w, h), (160, 120));
    let mdhd = child(trak, &["mdia", "mdhd"]);
    let (timescale, duration) = if mdhd[0] == 0 {
        (
            u32::from_be_bytes(mdhd[12..16].try_into().unwrap()) as f64,
            u32::from_be_bytes(mdhd[16..20].try_into().unwrap()) as f64,
        )
    } else {
        (
            u32::from_be_bytes(mdhd[20..24].try_into().unwrap()) as f64,
            u64::from_be_bytes(mdhd[24..32].try_into().unwrap()) as f64,
        )
    };
    assert!(
        (duration / timescale - 10.0).abs() < 0.05,
        "duration {}",
        duration / timescale
    );
    let stbl = child(trak, &["mdia", "minf", "stbl"]);
    let stsd = child(stbl, &["stsd"]);
    assert_eq!(&stsd[12..16], b"avc1", "sample entry");
    // stsz: version/flags, sample_size, sample_count.
    let stsz = child(stbl, &["stsz"]);
    let count = u32::from_be_bytes(stsz[8..12].try_into().unwrap());
    assert_eq!(count, 300);
    // PNG frames on request: 300 of them, the asked size.
    let pngs = std::fs::read_dir(&frames).unwrap().count();
    assert_eq!(pngs, 300);
    let last = Image::read_png(&frames.join("frame_00300.png")).unwrap();
    assert_eq!((last.width, last.height), (160, 120));
    if armsim_render::video::ffmpeg_available() {
        let out = std::process::Command::new("ffprobe")
            .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
            .args([
                "-show_entries",
                "stream=nb_read_frames,width,height,codec_name",
            ])
            .args(["-of", "csv=p=0"])
            .arg(&mp4)
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout).trim().to_string();
        assert_eq!(text, "h264,160,120,300", "ffprobe: {text}");
    }
}

/// An interrupt mid-video (the flag set from the progress callback at frame 40) stops with
/// `Interrupted`, leaves an older video under the final name untouched and no partial file.
#[test]
fn an_interrupted_render_leaves_no_partial_mp4() {
    let dir = tempfile::tempdir().unwrap();
    let recording = Recording::read(&recording_10s(dir.path())).unwrap();
    let mp4 = dir.path().join("video.mp4");
    std::fs::write(&mp4, b"an earlier video").unwrap();
    let job = MovieJob {
        mp4: Some(mp4.clone()),
        ..bare_job(96, 64, 30.0)
    };
    let cancel = AtomicBool::new(false);
    let e = render_recording(gpu(), &ur5(), &recording, &job, &cancel, &|done, _| {
        if done >= 40 {
            cancel.store(true, Ordering::SeqCst);
        }
    })
    .unwrap_err();
    assert!(matches!(e, RenderError::Interrupted { .. }), "{e}");
    assert_eq!(std::fs::read(&mp4).unwrap(), b"an earlier video");
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("partial"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

/// `--encoder ffmpeg`: raw frames piped to the ffmpeg on PATH give the same frame count and size
/// (skipped where no ffmpeg is installed; CI installs one).
#[test]
fn the_ffmpeg_encoder_writes_every_frame() {
    if !armsim_render::video::ffmpeg_available() {
        eprintln!("no ffmpeg on PATH: skipped");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let recording = Recording::read(&recording_10s(dir.path())).unwrap();
    let mp4 = dir.path().join("ff.mp4");
    let job = MovieJob {
        speed: 5.0,
        encoder: EncoderKind::Ffmpeg,
        mp4: Some(mp4.clone()),
        caption: Some("nn".into()),
        ..bare_job(128, 96, 24.0)
    };
    let stats = render_recording(
        gpu(),
        &ur5(),
        &recording,
        &job,
        &AtomicBool::new(false),
        &|_, _| {},
    )
    .unwrap();
    // 9.99 s at 5x and 24 fps: round(47.95) = 48 frames.
    assert_eq!(stats.video.frames, 48);
    let out = std::process::Command::new("ffprobe")
        .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
        .args([
            "-show_entries",
            "stream=nb_read_frames,width,height,codec_name",
        ])
        .args(["-of", "csv=p=0"])
        .arg(&mp4)
        .output()
        .unwrap();
    assert_eq!(
        String::from_utf8_lossy(&out.stdout).trim(),
        "h264,128,96,48"
    );
}

/// Colours users expect: a mesh file's material that an exporter left as a placeholder (Blender's
/// `None` with its 0.8 grey, as in pybullet's KUKA iiwa OBJs) gives way to the URDF's colour; a
/// material someone chose (a red `paint`) is the file's; without a URDF colour the placeholder's
/// own grey is kept. No GPU needed: the scene's colours are read.
#[test]
fn a_placeholder_mesh_material_gives_way_to_the_urdf_colour() {
    use armsim_render::{is_placeholder_material, RobotScene};
    assert!(is_placeholder_material("None", Some([0.8, 0.8, 0.8, 1.0])));
    assert!(is_placeholder_material(
        "Material.001",
        Some([0.2, 0.5, 0.1, 1.0])
    ));
    assert!(is_placeholder_material("steel", Some([0.5, 0.5, 0.5, 1.0])));
    assert!(!is_placeholder_material(
        "paint",
        Some([1.0, 0.0, 0.0, 1.0])
    ));
    let dir = tempfile::tempdir().unwrap();
    let cube = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n";
    let faces = "f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n";
    for (name, kd) in [("none", "0.8 0.8 0.8"), ("paint", "1 0 0")] {
        let mat = if name == "none" { "None" } else { "paint" };
        std::fs::write(
            dir.path().join(format!("{name}.mtl")),
            format!("newmtl {mat}\nKd {kd}\n"),
        )
        .unwrap();
        std::fs::write(
            dir.path().join(format!("{name}.obj")),
            format!("mtllib {name}.mtl\n{cube}usemtl {mat}\n{faces}"),
        )
        .unwrap();
    }
    let urdf = |mesh: &str, color: &str| {
        format!(
            r#"<robot name="c"><link name="base"><visual><geometry><mesh filename="{mesh}.obj"/></geometry>{color}</visual></link></robot>"#
        )
    };
    let orange = r#"<material name="orange"><color rgba="1 0.5 0 1"/></material>"#;
    let color_of = |text: String| {
        let path = dir.path().join("c.urdf");
        std::fs::write(&path, text).unwrap();
        let model = load_urdf(&path, &LoadOptions::default()).unwrap();
        RobotScene::new(&model).unwrap().drawables[0].color
    };
    let lin = armsim_render::srgb_to_linear;
    let near = |a: [f32; 4], b: [f32; 3]| (0..3).all(|i| (a[i] - lin(b[i])).abs() < 1e-5);
    let c = color_of(urdf("none", orange));
    assert!(near(c, [1.0, 0.5, 0.0]), "{c:?}");
    let c = color_of(urdf("paint", orange));
    assert!(near(c, [1.0, 0.0, 0.0]), "{c:?}");
    let c = color_of(urdf("none", ""));
    assert!(near(c, [0.8, 0.8, 0.8]), "{c:?}");
}

/// The reference ("ghost") arm: where q = q_ref it coincides with the arm and changes no pixel
/// (its depth equals the arm's, which it does not pass); with joint 1 at +90° in the reference it
/// shows where the arm at that pose would be and nowhere else (every changed pixel within a pixel of
/// that pose's silhouette, and it covers ≥ 90% of the part of that silhouette over the background), tinted
/// toward its cyan (blue rises more than red in ≥ 95% of the changed pixels).
#[test]
fn the_ghost_arm_coincides_at_the_reference_and_shows_an_offset() {
    use armsim_render::snapshot_with_ghost;
    let gpu = gpu();
    let model = ur5();
    let n = 240u32;
    let (camera, opts, q_a, q_b) = top_down(n);
    let a = snapshot(gpu.clone(), &model, &q_a, &camera, opts).unwrap();
    let b = snapshot(gpu.clone(), &model, &q_b, &camera, opts).unwrap();
    let same = snapshot_with_ghost(gpu.clone(), &model, &q_a, &q_a, &camera, opts).unwrap();
    let worst = a
        .rgba
        .iter()
        .zip(&same.rgba)
        .map(|(x, y)| x.abs_diff(*y))
        .max()
        .unwrap();
    assert_eq!(
        worst, 0,
        "a ghost at the arm's own pose changed a pixel by {worst}"
    );
    let off = snapshot_with_ghost(gpu, &model, &q_a, &q_b, &camera, opts).unwrap();
    let bg = a.pixel(0, 0);
    let (ma, mb) = (mask(&a, bg), mask(&b, bg));
    fn px(img: &Image, i: usize) -> &[u8] {
        &img.rgba[4 * i..4 * i + 3]
    }
    let changed: Vec<usize> = (0..(n * n) as usize)
        .filter(|&i| px(&a, i) != px(&off, i))
        .collect();
    // Edge smoothing (4× MSAA, or the smoothing pass where the backend has none) tints pixels up
    // to one pixel past the silhouette's thresholded mask: count those as inside.
    let near_b = dilate(&mb, n as usize);
    let outside = changed.iter().filter(|&&i| !near_b[i]).count();
    let over_background: Vec<usize> = (0..(n * n) as usize).filter(|&i| mb[i] && !ma[i]).collect();
    let covered = over_background
        .iter()
        .filter(|&&i| px(&a, i) != px(&off, i))
        .count();
    let tinted = changed
        .iter()
        .filter(|&&i| {
            let (o, g) = (px(&a, i), px(&off, i));
            g[2] as i32 - o[2] as i32 > g[0] as i32 - o[0] as i32
        })
        .count();
    eprintln!(
        "ghost: {} changed px, {outside} outside the q_ref silhouette, covers {covered} of {} over the background, {tinted} tinted",
        changed.len(),
        over_background.len()
    );
    assert!(changed.len() > 500, "{} pixels changed", changed.len());
    assert!(
        outside <= changed.len() / 100,
        "{outside} changed pixels outside the silhouette"
    );
    assert!(
        covered * 10 >= over_background.len() * 9,
        "{covered} of {}",
        over_background.len()
    );
    assert!(
        tinted * 100 >= changed.len() * 95,
        "{tinted} of {} tinted",
        changed.len()
    );
}

/// A movie of `width`×`height` at `fps`, real speed, openh264, no outputs and nothing drawn over
/// the frames: each test sets what it checks.
fn bare_job(width: u32, height: u32, fps: f64) -> MovieJob {
    MovieJob {
        options: RenderOptions {
            width,
            height,
            ..Default::default()
        },
        camera: CameraSpec::default(),
        fps,
        speed: 1.0,
        encoder: EncoderKind::OpenH264,
        mp4: None,
        frames_dir: None,
        caption: None,
        error_chart: None,
        ghost: false,
        trail: false,
    }
}

/// `rows` samples at 100 Hz of the UR5 at HOME, its shoulder_pan swinging as amplitude·sin(0.6 t)
/// \[rad\], written as `RUN/csv/MODE/rep01.csv`; with `errors`, zero `JOINT.e_rad` columns too.
fn swinging(dir: &Path, mode: &str, rows: usize, amplitude: f64, errors: bool) -> PathBuf {
    let names = [
        "shoulder_pan_joint",
        "shoulder_lift_joint",
        "elbow_joint",
        "wrist_1_joint",
        "wrist_2_joint",
        "wrist_3_joint",
    ];
    use armsim_output::recording::{Column, TIME};
    let mut s = String::from(TIME);
    for n in names {
        s += &format!(",{}", Column::LinkAngle.name(n));
        if errors {
            s += &format!(",{}", Column::Error.name(n));
        }
    }
    s.push('\n');
    for k in 0..rows {
        let t = k as f64 * 0.01;
        s += &format!("{t:.4}");
        for (j, h) in HOME.iter().enumerate() {
            let q = if j == 0 {
                amplitude * (0.6 * t).sin()
            } else {
                *h
            };
            s += &format!(",{q:.7e}");
            if errors {
                s += ",0";
            }
        }
        s.push('\n');
    }
    let csv = dir.join(format!("csv/{mode}/rep01.csv"));
    std::fs::create_dir_all(csv.parent().unwrap()).unwrap();
    std::fs::write(&csv, s).unwrap();
    csv
}

/// Two modes side by side: the frame has the asked size, the video as many frames as the last
/// recording needs (10 s at 10 fps; the first lasts 8 s and holds its last pose), each half shows its
/// own recording (the moving arm's half changes between frames, the still arm's does not), and a
/// width that does not split in two even halves is refused.
#[test]
fn a_comparison_puts_two_modes_side_by_side() {
    let dir = tempfile::tempdir().unwrap();
    let moving = Recording::read(&swinging(dir.path(), "nn_fuzzy", 1001, 0.8, false)).unwrap();
    let still = Recording::read(&swinging(dir.path(), "none", 801, 0.0, false)).unwrap();
    let frames = dir.path().join("frames");
    let mut job = MovieJob {
        frames_dir: Some(frames.clone()),
        ..bare_job(320, 120, 10.0)
    };
    let sides = [
        (&still, "none".to_string()),
        (&moving, "nn_fuzzy".to_string()),
    ];
    let stats = render_comparison(
        gpu(),
        &ur5(),
        &sides,
        &job,
        &AtomicBool::new(false),
        &|_, _| {},
    )
    .unwrap();
    assert_eq!(stats.video.frames, 100);
    let mut pngs: Vec<PathBuf> = std::fs::read_dir(&frames)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    pngs.sort();
    assert_eq!(pngs.len(), 100);
    let a = Image::read_png(&pngs[0]).unwrap();
    let b = Image::read_png(&pngs[25]).unwrap();
    assert_eq!((a.width, a.height), (320, 120));
    let half = |img: &Image, right: bool| -> Vec<u8> {
        let mut out = Vec::new();
        for y in 0..img.height as usize {
            let row = &img.rgba[y * 320 * 4..(y + 1) * 320 * 4];
            out.extend_from_slice(if right {
                &row[160 * 4..]
            } else {
                &row[..160 * 4]
            });
        }
        out
    };
    assert_eq!(
        half(&a, false),
        half(&b, false),
        "the still arm's half changed"
    );
    let changed = half(&a, true)
        .iter()
        .zip(half(&b, true))
        .filter(|(x, y)| x != &y)
        .count();
    assert!(
        changed > 200,
        "the moving arm's half changed in {changed} bytes only"
    );
    job.options.width = 322;
    let err = render_comparison(
        gpu(),
        &ur5(),
        &sides,
        &job,
        &AtomicBool::new(false),
        &|_, _| {},
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("even parts"), "{err}");
}

/// The end-effector trail: drawn over the frame in orange where the end effector went in the last
/// 3 s. Against the same frame without it, every changed pixel turned towards orange (red up, blue
/// down), a swinging arm leaves a long trail, and an arm at rest only a dot. Bounds: at 320×240 the
/// trail is 1.5 px wide with a 1 px soft edge, so a dot covers about π·1.25² ≈ 5 px (40 allows for
/// the soft edge on any sub-pixel position); the swinging flange sweeps tens of centimetres in 3 s,
/// a path of well over 100 px at this framing, ≥ 150 px of trail (measured: 182 px, and 6 px at rest).
#[test]
fn the_trail_follows_the_end_effector() {
    let dir = tempfile::tempdir().unwrap();
    let moving = Recording::read(&swinging(dir.path(), "nn_fuzzy", 601, 0.8, false)).unwrap();
    let still = Recording::read(&swinging(dir.path(), "none", 601, 0.0, false)).unwrap();
    let frame_at_5s = |recording: &Recording, trail: bool| -> Image {
        let frames = dir
            .path()
            .join(format!("f-{trail}-{}", recording.duration()));
        let _ = std::fs::remove_dir_all(&frames);
        let job = MovieJob {
            frames_dir: Some(frames.clone()),
            trail,
            ..bare_job(320, 240, 2.0)
        };
        render_recording(
            gpu(),
            &ur5(),
            recording,
            &job,
            &AtomicBool::new(false),
            &|_, _| {},
        )
        .unwrap();
        let mut pngs: Vec<PathBuf> = std::fs::read_dir(&frames)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        pngs.sort();
        Image::read_png(&pngs[10]).unwrap()
    };
    let changed = |recording: &Recording| -> usize {
        let (with, without) = (frame_at_5s(recording, true), frame_at_5s(recording, false));
        let mut n = 0;
        for (a, b) in with.rgba.chunks(4).zip(without.rgba.chunks(4)) {
            if a[..3] != b[..3] {
                n += 1;
                assert!(
                    a[0] >= b[0] && a[2] <= b[2],
                    "a trail pixel {a:?} over {b:?} is not more orange"
                );
            }
        }
        n
    };
    let (long, dot) = (changed(&moving), changed(&still));
    eprintln!("trail: {long} px swinging, {dot} px at rest");
    assert!(long > 150, "the swinging arm's trail covers {long} px");
    assert!(dot < 40, "the still arm's trail covers {dot} px");
}

/// A red base box and, above it, a one-joint arm box. Seen from straight above.
const BOXES_URDF: &str = r#"<?xml version="1.0"?>
<robot name="boxes">
  <link name="base">
    <visual><geometry><box size="0.9 0.9 0.1"/></geometry>
      <material name="red"><color rgba="0.8 0.1 0.1 1"/></material></visual>
  </link>
  <joint name="swing" type="revolute">
    <parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <link name="arm">
    <inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.45 0 0"/><geometry><box size="0.9 0.16 0.05"/></geometry>
      <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material></visual>
  </link>
</robot>
"#;

/// Transparency composes: the translucent reference box (the arm turned by 1.9 rad, drawn as the
/// ghost) over the opaque red base box and over the background, against a golden
/// (`tests/golden/translucent_boxes.png`, lavapipe; `ARMSIM_BLESS=1` rewrites it; 1.5 levels as
/// above). And the composite is a blend: on the ghost's top face, which is lit evenly (no shadows, no
/// grid), `out = α·G + (1 − α)·under` must give the same ghost colour G from the pixels over the
/// red box as from those over the background next to them (within 3 levels of 255: 8-bit rounding
/// of `out` and `under`, divided by α). Before the ghost culled its back faces, both faces of a box
/// blended (two layers) and G came out negative.
#[test]
fn a_translucent_box_composes_over_an_opaque_one() {
    let model =
        armsim_model::parse_urdf(BOXES_URDF, Path::new("boxes.urdf"), &LoadOptions::default())
            .unwrap();
    let camera = CameraSpec {
        eye: Some([0.0, 0.0, 3.0]),
        target: Some([0.0, 0.0, 0.0]),
        fov_deg: Some(40.0),
        ..Default::default()
    };
    let n = 200u32;
    let opts = RenderOptions {
        width: n,
        height: n,
        ..small(false, false)
    };
    let gpu = gpu();
    let plain = snapshot(gpu.clone(), &model, &[0.0], &camera, opts).unwrap();
    let ghosted =
        armsim_render::snapshot_with_ghost(gpu.clone(), &model, &[0.0], &[1.9], &camera, opts)
            .unwrap();
    let path = PathBuf::from("tests/golden/translucent_boxes.png");
    if std::env::var("ARMSIM_BLESS").is_ok() {
        ghosted.write_png(&path).unwrap();
    }
    let golden = Image::read_png(&path).unwrap();
    let err = ghosted.mean_abs_error(&golden).unwrap();
    assert!(
        err <= 1.5,
        "translucent boxes: mean abs error {err:.3} > 1.5 levels"
    );
    // The ghost's pixels: changed by it, away from its edges (a 3 px margin of unchanged
    // neighbours' influence is avoided by taking pixels whose 5×5 block all changed).
    let idx = |x: u32, y: u32| ((y * n + x) * 4) as usize;
    let changed = |x: u32, y: u32| {
        plain.rgba[idx(x, y)..idx(x, y) + 3] != ghosted.rgba[idx(x, y)..idx(x, y) + 3]
    };
    let red = |x: u32, y: u32| {
        let p = &plain.rgba[idx(x, y)..idx(x, y) + 3];
        p[0] > 100 && p[1] < 60
    };
    let bg = plain.pixel(0, 0);
    let is_bg = |x: u32, y: u32| plain.rgba[idx(x, y)..idx(x, y) + 3] == bg[..3];
    let alpha = armsim_render::GHOST_COLOR[3] as f64;
    let (mut over_red, mut over_bg) = (Vec::new(), Vec::new());
    for y in 3..n - 3 {
        for x in 3..n - 3 {
            let inner = (x - 2..=x + 2).all(|a| (y - 2..=y + 2).all(|b| changed(a, b)));
            if !inner {
                continue;
            }
            let (u, o) = (
                &plain.rgba[idx(x, y)..idx(x, y) + 3],
                &ghosted.rgba[idx(x, y)..idx(x, y) + 3],
            );
            // G in linear light per channel.
            let lin = |c: u8| {
                let v = c as f64 / 255.0;
                if v <= 0.04045 {
                    v / 12.92
                } else {
                    ((v + 0.055) / 1.055).powf(2.4)
                }
            };
            let g: Vec<f64> = (0..3)
                .map(|c| (lin(o[c]) - (1.0 - alpha) * lin(u[c])) / alpha)
                .collect();
            let all_red = (x - 2..=x + 2).all(|a| (y - 2..=y + 2).all(|b| red(a, b)));
            let all_bg = (x - 2..=x + 2).all(|a| (y - 2..=y + 2).all(|b| is_bg(a, b)));
            // Near the red box's edge (within 12 px of the other kind), so that the ghost face's own
            // shading (its specular term moves across the face) is the same on both sides.
            let near = |want_red: bool| {
                (x.saturating_sub(12)..=(x + 12).min(n - 1)).any(|a| {
                    (y.saturating_sub(12)..=(y + 12).min(n - 1))
                        .any(|b| changed(a, b) && if want_red { red(a, b) } else { is_bg(a, b) })
                })
            };
            if all_red && near(false) {
                over_red.push(g);
            } else if all_bg && near(true) {
                over_bg.push(g);
            }
        }
    }
    assert!(
        over_red.len() > 50 && over_bg.len() > 50,
        "{} over red, {} over the background",
        over_red.len(),
        over_bg.len()
    );
    let mean = |v: &[Vec<f64>]| -> Vec<f64> {
        (0..3)
            .map(|c| v.iter().map(|g| g[c]).sum::<f64>() / v.len() as f64)
            .collect()
    };
    let (a, b) = (mean(&over_red), mean(&over_bg));
    let to8 = |v: f64| {
        255.0
            * if v <= 0.0031308 {
                12.92 * v
            } else {
                1.055 * v.powf(1.0 / 2.4) - 0.055
            }
    };
    for c in 0..3 {
        eprintln!(
            "channel {c}: G {:.2} over red, {:.2} over the background",
            to8(a[c]),
            to8(b[c])
        );
        assert!(
            (to8(a[c]) - to8(b[c])).abs() <= 3.0,
            "channel {c}: the ghost's colour from over the red box {:.1} against over the background {:.1}",
            to8(a[c]),
            to8(b[c])
        );
    }
}

/// A frame whose poses did not move (by `REPEAT_TOLERANCE_PX` of a pixel and of a shadow texel)
/// since the last drawn one repeats it instead of drawing: the same pose twice is one frame drawn
/// and one repeated, bit-identical; a pose 1e-7 rad away on the shoulder (under 1e-7 m at the
/// tool, about 1e-5 of a pixel here) is repeated too, and the repeat is within 0.64 levels (mean)
/// of that pose drawn fresh. The largest shoulder nudge still repeated (doubling from 1e-5 rad)
/// moves no vertex by more than the 0.25 px tolerance, so its repeat is off from that pose drawn
/// fresh by about δ·|∇I| at most: this frame's mean |∇I| (x plus y, mean over RGB) is 5.4 levels
/// per px, 1.35 levels at 0.25 px; the bound is twice that, 2.7. A 0.01 rad turn is drawn and
/// changes the frame.
#[test]
fn a_still_frame_repeats_the_last_drawn_one() {
    use armsim_render::Renderer;
    let gpu = gpu();
    let model = ur5();
    let scene = armsim_render::RobotScene::new(&model).unwrap();
    let mut ws = scene.workspace();
    let pose = |q: &[f64], ws: &mut armsim_dynamics::Workspace| {
        let mut poses = Vec::new();
        scene.pose(ws, q, &mut poses);
        poses
    };
    let home = pose(&HOME, &mut ws);
    let stage = Renderer::stage_for(&scene, &home);
    let opts = small(true, true);
    let camera = CameraSpec::default().resolve_box(stage.lo, stage.hi, 256.0 / 192.0);
    let mut r = Renderer::new(gpu.clone(), &scene, opts, stage).unwrap();
    let a = r.render(&camera, &home).unwrap();
    let b = r.render(&camera, &home).unwrap();
    assert_eq!((r.frames_drawn(), r.frames_repeated()), (1, 1));
    assert!(a.rgba == b.rgba);
    let mut q = HOME;
    q[1] += 1e-7;
    let nudged = pose(&q, &mut ws);
    let c = r.render(&camera, &nudged).unwrap();
    assert_eq!((r.frames_drawn(), r.frames_repeated()), (1, 2));
    let fresh = Renderer::new(gpu.clone(), &scene, opts, stage)
        .unwrap()
        .render(&camera, &nudged)
        .unwrap();
    let err = c.mean_abs_error(&fresh).unwrap();
    eprintln!("a repeat against its pose drawn fresh: {err:.4} levels");
    assert!(err <= 0.64, "{err}");
    // The largest nudge that is still repeated, against that pose drawn fresh.
    let mut nudge = 1e-5;
    let mut last_repeat = None;
    loop {
        let mut q = HOME;
        q[1] += nudge;
        let poses = pose(&q, &mut ws);
        let mut probe = Renderer::new(gpu.clone(), &scene, opts, stage).unwrap();
        probe.render(&camera, &home).unwrap();
        let image = probe.render(&camera, &poses).unwrap();
        if probe.frames_repeated() == 0 {
            break;
        }
        last_repeat = Some((nudge, image, poses));
        nudge *= 2.0;
    }
    let (largest, repeat, poses) = last_repeat.expect("a 1e-5 rad nudge is repeated");
    let fresh = Renderer::new(gpu.clone(), &scene, opts, stage)
        .unwrap()
        .render(&camera, &poses)
        .unwrap();
    let err = repeat.mean_abs_error(&fresh).unwrap();
    eprintln!("the largest nudge repeated, {largest:.2e} rad: {err:.4} levels from it drawn fresh");
    assert!(err <= 2.7, "{err}");
    q[1] += 0.01;
    let moved = pose(&q, &mut ws);
    let d = r.render(&camera, &moved).unwrap();
    assert_eq!((r.frames_drawn(), r.frames_repeated()), (2, 2));
    assert!(d.rgba != a.rgba);
}

/// A frame drawn under the camera, light and look of the last drawn one redraws only the region
/// its moved parts (at both poses, with their shadows) can reach and keeps the rest: each frame of
/// a sequence is byte for byte the frame a renderer drawing every frame whole gives, with the
/// smoothing pass and without, with the ghost arm and shadows, frames in flight two at a time.
/// The sequence moves the wrist alone (a small region), then the elbow, the base (most of the
/// frame: drawn whole) and the ghost alone.
#[test]
fn a_partial_redraw_gives_the_frame_drawn_whole() {
    use armsim_render::{Antialias, Renderer};
    let gpu = gpu();
    let model = ur5();
    let scene = armsim_render::RobotScene::new(&model).unwrap();
    let mut ws = scene.workspace();
    let mut pose = |q: &[f64]| {
        let mut poses = Vec::new();
        scene.pose(&mut ws, q, &mut poses);
        poses
    };
    let mut steps: Vec<([f64; 6], [f64; 6])> = Vec::new();
    let mut q = HOME;
    let reference = HOME;
    for k in 0..4 {
        q[5] += 0.05 * (k + 1) as f64;
        steps.push((q, reference));
    }
    for _ in 0..3 {
        q[2] -= 0.04;
        steps.push((q, reference));
    }
    q[0] += 0.6;
    steps.push((q, reference));
    let mut shifted = reference;
    for _ in 0..2 {
        shifted[4] += 0.08;
        steps.push((q, shifted));
    }
    let home = pose(&HOME);
    let stage = Renderer::stage_for(&scene, &home);
    for antialias in [Antialias::Smooth, Antialias::Off] {
        let opts = RenderOptions {
            width: 320,
            height: 240,
            antialias,
            ..Default::default()
        };
        let camera = CameraSpec::default().resolve_box(stage.lo, stage.hi, 320.0 / 240.0);
        let mut run = |partial: bool| {
            let mut r = Renderer::new(gpu.clone(), &scene, opts, stage).unwrap();
            r.set_partial_redraw(partial);
            let mut frames = Vec::new();
            for (q, g) in &steps {
                let (arm, ghost) = (pose(q), pose(g));
                frames.extend(r.submit_with_ghost(&camera, &arm, Some(&ghost)).unwrap());
            }
            frames.extend(r.flush().unwrap());
            (frames, r.pixels_drawn(), r.frames_drawn())
        };
        let (whole, whole_pixels, drawn) = run(false);
        let (partial, partial_pixels, partial_drawn) = run(true);
        assert_eq!((drawn, partial_drawn), (steps.len(), steps.len()));
        assert_eq!(whole_pixels, 320 * 240 * steps.len() as u64);
        let share = partial_pixels as f64 / whole_pixels as f64;
        eprintln!(
            "{antialias:?}: partial redraws rasterised {:.0}% of the pixels",
            100.0 * share
        );
        // Under the three quarters above which a frame is drawn whole: partial frames happened.
        assert!(share < 0.7, "partial redraws drew {share:.2} of the pixels");
        for (k, (a, b)) in whole.iter().zip(&partial).enumerate() {
            let differing = a.rgba.iter().zip(&b.rgba).filter(|(x, y)| x != y).count();
            assert_eq!(
                differing, 0,
                "{antialias:?}, frame {k}: {differing} bytes differ"
            );
        }
    }
}

/// MuJoCo's headlight (`RenderOptions::headlight`): the light at the eye, pointing where the
/// camera looks. A face seen head-on is then lit the same whichever face it is: the top of a box
/// seen from above and its side seen from the side give the same centre pixel (within 2 levels per
/// channel: the faces' interpolated positions differ in their last bits), where the default light
/// (from behind the camera's shoulder, about 55° up) lights them differently (more than 10 levels
/// apart). A headlight draws no shadows: `shadows` on gives the frame byte for byte.
#[test]
fn a_headlight_lights_what_the_camera_faces() {
    let path = Path::new("tests/fixtures/box.urdf");
    let model = load_urdf(path, &LoadOptions::default()).unwrap();
    let gpu = gpu();
    let top = CameraSpec {
        eye: Some([0.0, 0.0, 1.5]),
        target: Some([0.0, 0.0, 0.2]),
        ..Default::default()
    };
    let side = CameraSpec {
        eye: Some([1.5, 0.0, 0.1]),
        target: Some([0.1, 0.0, 0.1]),
        ..Default::default()
    };
    let look = |headlight: bool, shadows: bool| RenderOptions {
        width: 64,
        height: 64,
        shadows,
        grid: false,
        headlight,
        antialias: armsim_render::Antialias::Off,
        ..Default::default()
    };
    let centre = |camera: &CameraSpec, options: RenderOptions| {
        snapshot(gpu.clone(), &model, &[0.0], camera, options)
            .unwrap()
            .pixel(32, 32)
    };
    let apart = |a: [u8; 4], b: [u8; 4]| (0..3).map(|k| a[k].abs_diff(b[k])).max().unwrap();
    let (head_top, head_side) = (
        centre(&top, look(true, false)),
        centre(&side, look(true, false)),
    );
    let (sun_top, sun_side) = (
        centre(&top, look(false, false)),
        centre(&side, look(false, false)),
    );
    eprintln!("headlight {head_top:?} {head_side:?}, default light {sun_top:?} {sun_side:?}");
    assert!(
        apart(head_top, head_side) <= 2,
        "{head_top:?} against {head_side:?}"
    );
    assert!(
        apart(sun_top, sun_side) > 10,
        "{sun_top:?} against {sun_side:?}"
    );
    for camera in [&top, &side] {
        let with = snapshot(gpu.clone(), &model, &[0.0], camera, look(true, true)).unwrap();
        let without = snapshot(gpu.clone(), &model, &[0.0], camera, look(true, false)).unwrap();
        assert!(with.rgba == without.rgba, "a headlight drew shadows");
    }
}

/// A UV sphere of radius `r` as an OBJ with one smooth normal per vertex, `n` segments around.
fn write_smooth_sphere_obj(path: &Path, r: f64, n: usize) {
    let rings = n / 2;
    let mut s = String::from("# sphere\n");
    for i in 0..=rings {
        let theta = std::f64::consts::PI * i as f64 / rings as f64;
        for j in 0..=n {
            let phi = 2.0 * std::f64::consts::PI * j as f64 / n as f64;
            let u = [
                theta.sin() * phi.cos(),
                theta.sin() * phi.sin(),
                theta.cos(),
            ];
            s += &format!("v {} {} {}\n", r * u[0], r * u[1], r * u[2]);
            s += &format!("vn {} {} {}\n", u[0], u[1], u[2]);
        }
    }
    let at = |i: usize, j: usize| i * (n + 1) + j + 1;
    for i in 0..rings {
        for j in 0..n {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
            s += &format!("f {a}//{a} {b}//{b} {c}//{c}\nf {c}//{c} {b}//{b} {d}//{d}\n");
        }
    }
    std::fs::write(path, s).unwrap();
}

/// Simplification ([`RenderOptions::detail_px`]): a dense smooth sphere (40,000 triangles) read
/// from a file, beside a primitive sphere (1,680), draws under a quarter of the triangles at the
/// default 0.5 px and looks the same: the frames differ by under half a level on average and
/// their silhouettes agree (IoU above 0.99). Neither bound follows from the half-pixel tolerance
/// (which bounds geometry, not shading); they are margins well above what it gives (measured:
/// 0.011 levels, IoU 1.0). `detail_px` 0 draws the mesh as loaded, and
/// the bundled UR5's primitives are never simplified: its frames are the same bytes either way.
#[test]
fn a_dense_mesh_draws_fewer_triangles_and_looks_the_same() {
    let dir = tempfile::tempdir().unwrap();
    write_smooth_sphere_obj(&dir.path().join("sphere.obj"), 0.15, 200);
    let path = dir.path().join("sphere.urdf");
    std::fs::write(
        &path,
        urdf(r#"<mesh filename="sphere.obj"/>"#, "0.6 0.6 0.62 1"),
    )
    .unwrap();
    let gpu = gpu();
    let draw = |model: &RobotModel, detail_px: f64| {
        let scene = armsim_render::RobotScene::new(model).unwrap();
        let mut ws = scene.workspace();
        let mut poses = Vec::new();
        scene.pose(&mut ws, &vec![0.3; model.dof()], &mut poses);
        let stage = armsim_render::Renderer::stage_for(&scene, &poses);
        let options = RenderOptions {
            width: 320,
            height: 240,
            detail_px,
            ..small(true, true)
        };
        let camera = CameraSpec::default().resolve_box(stage.lo, stage.hi, 320.0 / 240.0);
        let mut r = armsim_render::Renderer::new(gpu.clone(), &scene, options, stage).unwrap();
        let img = r.render(&camera, &poses).unwrap();
        (img, r.triangles())
    };
    let model = load_urdf(&path, &LoadOptions::default()).unwrap();
    let (loaded, all) = draw(&model, 0.0);
    let (simple, fewer) = draw(&model, 0.5);
    let err = simple.mean_abs_error(&loaded).unwrap();
    let bg = loaded.pixel(0, 0);
    let overlap = iou(&mask(&simple, bg), &mask(&loaded, bg));
    eprintln!(
        "{all} -> {fewer} triangles; mean error {err:.3} levels, silhouette IoU {overlap:.4}"
    );
    assert!(all > 40_000 && fewer * 4 < all, "{all} -> {fewer}");
    assert!(err < 0.5, "mean error {err}");
    assert!(overlap > 0.99, "IoU {overlap}");
    let ur5 = ur5();
    let ((a, ta), (b, tb)) = (draw(&ur5, 0.0), draw(&ur5, 0.5));
    assert!(a.rgba == b.rgba && ta == tb, "primitives changed");
}

/// `tris` as an OBJ, each triangle its own three vertices (the loader welds nothing; the renderer's
/// solid test welds by position).
fn write_obj_triangles(path: &Path, tris: &[[[f32; 3]; 3]]) {
    let mut s = String::new();
    for t in tris {
        for v in t {
            s += &format!("v {} {} {}\n", v[0], v[1], v[2]);
        }
    }
    for i in 0..tris.len() {
        s += &format!("f {} {} {}\n", 3 * i + 1, 3 * i + 2, 3 * i + 3);
    }
    std::fs::write(path, s).unwrap();
}

/// Back faces are culled only where no eye can see them (crates/armsim-render/src/solid.rs):
/// - a closed cube draws as the same cube opened by a hair (one corner of one triangle moved by
///   1 µm, 1/2000 of a pixel here, so that it is no longer a solid and both its sides are drawn):
///   no pixel differs by more than 2 levels (measured: 8 pixels by 1, where a front and a back
///   face tied; 2 is a margin over that, far under what a face culled by mistake gives, 86 levels
///   on 9,475 pixels for the mirrored cube below); and so does the cube mirrored
///   (scale −1 along x: the same cube, wound the other way), which is drawn with both sides;
/// - a box open at the top, seen from above, shows its inside (the floor of the box, a back
///   face from above), not the sky behind it;
/// - the eye inside a closed box sees its walls (all back faces from there), not the sky.
#[test]
fn culling_back_faces_hides_nothing_that_can_be_seen() {
    let dir = tempfile::tempdir().unwrap();
    let cube = cube_triangles();
    write_obj_triangles(&dir.path().join("closed.obj"), &cube);
    let mut hair = cube.clone();
    hair[0][0][0] += 1e-6;
    write_obj_triangles(&dir.path().join("hair.obj"), &hair);
    // cube_triangles' 5th quad is the +z face (triangles 8 and 9).
    let open: Vec<_> = cube
        .iter()
        .enumerate()
        .filter(|(i, _)| !(8..10).contains(i))
        .map(|(_, t)| *t)
        .collect();
    write_obj_triangles(&dir.path().join("open.obj"), &open);
    let gpu = gpu();
    let render = |mesh: &str, scale: &str, camera: &CameraSpec, grid: bool| {
        let path = dir.path().join(format!("{mesh}.urdf"));
        std::fs::write(
            &path,
            format!(
                r#"<robot name="c"><link name="base"><visual><origin xyz="0 0 0.1"/><geometry><mesh filename="{mesh}.obj" scale="{scale}"/></geometry></visual></link></robot>"#
            ),
        )
        .unwrap();
        let model = load_urdf(&path, &LoadOptions::default()).unwrap();
        let options = RenderOptions {
            grid,
            antialias: armsim_render::Antialias::Smooth,
            ..small(true, grid)
        };
        snapshot(gpu.clone(), &model, &[], camera, options).unwrap()
    };
    let oblique = CameraSpec {
        eye: Some([0.5, -0.4, 0.45]),
        target: Some([0.0, 0.0, 0.1]),
        ..Default::default()
    };
    let apart_images = |a: &Image, b: &Image| {
        let worst = a
            .rgba
            .iter()
            .zip(&b.rgba)
            .map(|(x, y)| x.abs_diff(*y))
            .max();
        let differing = a.rgba.chunks(4).zip(b.rgba.chunks(4));
        (
            differing.filter(|(x, y)| x != y).count(),
            worst.unwrap_or(0),
        )
    };
    let closed = render("closed", "1 1 1", &oblique, true);
    let (differing, worst) = apart_images(&closed, &render("hair", "1 1 1", &oblique, true));
    eprintln!("closed against opened by a hair: {differing} pixels differ, by at most {worst}");
    assert!(worst <= 2, "{differing} pixels differ, by up to {worst}");
    // Mirrored (its winding reversed by the transform), the centred cube is the same cube: drawn
    // with both sides, as a mirrored solid is, it looks the same; culling its (now clockwise) front
    // faces would show its inside.
    let (differing, worst) = apart_images(&closed, &render("closed", "-1 1 1", &oblique, true));
    eprintln!("mirrored: {differing} pixels differ, by at most {worst}");
    assert!(
        worst <= 2,
        "mirrored: {differing} pixels differ, by up to {worst}"
    );

    let above = CameraSpec {
        eye: Some([0.0, 0.0, 1.5]),
        target: Some([0.0, 0.0, 0.1]),
        ..Default::default()
    };
    let apart = |a: [u8; 4], b: [u8; 4]| (0..3).map(|k| a[k].abs_diff(b[k])).max().unwrap();
    let top = render("open", "1 1 1", &above, false);
    let sky = top.pixel(0, 0);
    let (w, h) = (top.width, top.height);
    let inside = top.pixel(w / 2, h / 2);
    eprintln!("open box from above: centre {inside:?}, sky {sky:?}");
    assert!(apart(inside, sky) > 10, "{inside:?} is the sky {sky:?}");

    // A 2 m box around the eye.
    let within = CameraSpec {
        eye: Some([0.2, -0.1, 0.15]),
        target: Some([-0.3, 0.2, 0.1]),
        ..Default::default()
    };
    let walls = render("closed", "10 10 10", &within, false);
    for (x, y) in [(w / 2, h / 2), (2, 2), (w - 3, h - 3)] {
        let p = walls.pixel(x, y);
        assert!(
            apart(p, sky) > 10,
            "({x}, {y}) inside the box: {p:?} is the sky"
        );
    }
}
