//! Builds a [`RobotModel`] from URDF text: the XML pass, urdf-rs, then the tree and its checks.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use nalgebra::{Isometry3, Matrix3, SymmetricEigen, Translation3, Unit, UnitQuaternion, Vector3};

use crate::error::{Location, ModelError, ModelWarning};
use crate::model::{
    Body, BodyJoint, Geometry, Joint, JointKind, Link, MassProperties, MimicJoint, RobotModel,
    Shape,
};
use crate::paths::PackagePaths;
use crate::xml_check;

/// A shape's origin, geometry and colour as read from the URDF.
type ShapeItem<'a> = (Isometry3<f64>, &'a urdf_rs::Geometry, Option<[f64; 4]>);

/// Options of [`load_urdf`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LoadOptions {
    /// Where `package://` URIs are found.
    pub package_paths: PackagePaths,
    /// Moving joints held fixed at a position \[rad or m\] and merged like fixed joints (a gripper's
    /// fingers): they are no degree of freedom. Each must name a moving joint, within its limits.
    pub locked: BTreeMap<String, f64>,
    /// The model is only drawn (`armsim snapshot`), never simulated: a moving link that neither has
    /// mass nor carries any (a gripper's finger without `<inertial>`) is a warning, where a model
    /// for dynamics refuses it. Default false.
    pub drawn_only: bool,
}

fn pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p.xyz[0], p.xyz[1], p.xyz[2]),
        UnitQuaternion::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]),
    )
}

/// Reads and builds the model of the URDF at `path`.
pub fn load_urdf(path: &Path, options: &LoadOptions) -> Result<RobotModel, ModelError> {
    let text = crate::error::read_text(path)?;
    parse_urdf(&text, path, options)
}

/// What every stage of [`parse_urdf`] reports against: the file, and the lines of its links and
/// joints.
struct Context<'a> {
    path: &'a Path,
    link_lines: &'a HashMap<String, u32>,
    joint_lines: &'a HashMap<String, u32>,
}

impl Context<'_> {
    fn at(&self, line: Option<u32>) -> Location {
        Location {
            file: self.path.to_path_buf(),
            line,
        }
    }

    fn link_line(&self, name: &str) -> Option<u32> {
        self.link_lines.get(name).copied()
    }

    fn joint_line(&self, name: &str) -> Option<u32> {
        self.joint_lines.get(name).copied()
    }

    fn joint_err(&self, j: &urdf_rs::Joint, message: String) -> ModelError {
        ModelError {
            location: self.at(self.joint_line(&j.name)),
            element: format!("<joint name=\"{}\">", j.name),
            message,
        }
    }
}

/// The tree's links and joints by index: each link's index by name, its parent joint, and the
/// joints under it (in file order).
struct Tree<'a> {
    link_index: HashMap<&'a str, usize>,
    parent_joint: Vec<Option<usize>>,
    children: Vec<Vec<usize>>,
}

/// A follower's coupling to the joint at the end of its chain of mimics: (leader, multiplier, offset).
type Couplings = BTreeMap<String, (String, f64, f64)>;

/// Builds the model from URDF `text`, attributing errors to `path` (also the base of relative
/// mesh paths): the XML pass, urdf-rs, then named stages over urdf-rs's tree (the tree, the mimic
/// chains and their couplings, the locks, the root, the depth-first walk that makes the bodies and
/// joints, the checks on what it reached, the degrees of freedom, the masses), each reporting
/// against the same file positions ([`Context`]).
pub fn parse_urdf(
    text: &str,
    path: &Path,
    options: &LoadOptions,
) -> Result<RobotModel, ModelError> {
    let facts = xml_check::check(text, path)?;
    let ctx = Context {
        path,
        link_lines: &facts.link_lines,
        joint_lines: &facts.joint_lines,
    };
    let robot = urdf_rs::read_from_string(&facts.sanitized).map_err(|e| ModelError {
        location: ctx.at(None),
        element: "<robot>".into(),
        message: format!("urdf-rs: {e}"),
    })?;
    let mut warnings = facts.warnings.clone();
    if robot.links.is_empty() {
        return Err(ModelError {
            location: ctx.at(Some(1)),
            element: "<robot>".into(),
            message: "no <link>: expected at least one link".into(),
        });
    }
    let tree = tree(&ctx, &robot)?;
    check_mimic_chains(&ctx, &robot, &mut warnings)?;
    let couplings = couplings(&ctx, &robot, &mut warnings)?;
    let locked_at = lock_followers(&ctx, options, &couplings, &mut warnings);
    let root = root_link(&ctx, &robot, &tree)?;
    let mut walk = Walk::default();
    walk.run(
        &ctx,
        &robot,
        &tree,
        root,
        options,
        &locked_at,
        &couplings,
        &mut warnings,
    )?;
    check_reached(&ctx, &robot, options, &walk)?;
    let Walk {
        links,
        mut bodies,
        joints,
        fixed_joints,
        locked_joints,
        ..
    } = walk;
    let (joints, mimic_joints) = split_dofs(joints, &mut bodies, &couplings);
    check_masses(&ctx, &bodies, options.drawn_only, &mut warnings)?;
    let links: Vec<Link> = links
        .into_iter()
        .map(|l| l.expect("every link visited"))
        .collect();
    Ok(RobotModel {
        name: robot.name,
        source: path.to_path_buf(),
        root_link: robot.links[root].name.clone(),
        joints,
        bodies,
        mimic_joints,
        links,
        fixed_joints,
        locked_joints,
        warnings,
    })
}

/// Each joint's parent and child links exist and differ, and no link has two parents.
fn tree<'a>(ctx: &Context, robot: &'a urdf_rs::Robot) -> Result<Tree<'a>, ModelError> {
    let link_index: HashMap<&str, usize> = robot
        .links
        .iter()
        .enumerate()
        .map(|(i, l)| (l.name.as_str(), i))
        .collect();
    let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
    for (ji, j) in robot.joints.iter().enumerate() {
        let Some(&p) = link_index.get(j.parent.link.as_str()) else {
            return Err(ctx.joint_err(j, format!("parent link `{}` is not defined", j.parent.link)));
        };
        let Some(&c) = link_index.get(j.child.link.as_str()) else {
            return Err(ctx.joint_err(j, format!("child link `{}` is not defined", j.child.link)));
        };
        if p == c {
            return Err(ctx.joint_err(j, format!("connects link `{}` to itself", j.child.link)));
        }
        if let Some(other) = parent_joint[c] {
            return Err(ctx.joint_err(
                j,
                format!(
                    "link `{}` already has the parent joint `{}`: not a tree",
                    j.child.link, robot.joints[other].name
                ),
            ));
        }
        parent_joint[c] = Some(ji);
        children[p].push(ji);
    }
    Ok(Tree {
        link_index,
        parent_joint,
        children,
    })
}

/// Every `<mimic>` names a joint of this URDF (else a warning: the joint is independent), and no
/// chain of mimics is a cycle.
fn check_mimic_chains(
    ctx: &Context,
    robot: &urdf_rs::Robot,
    warnings: &mut Vec<ModelWarning>,
) -> Result<(), ModelError> {
    let mimic: HashMap<&str, &str> = robot
        .joints
        .iter()
        .filter_map(|j| {
            j.mimic
                .as_ref()
                .map(|m| (j.name.as_str(), m.joint.as_str()))
        })
        .collect();
    for j in &robot.joints {
        let Some(&leader) = mimic.get(j.name.as_str()) else {
            continue;
        };
        if !robot.joints.iter().any(|k| k.name == leader) {
            warnings.push(ModelWarning {
                location: ctx.at(ctx.joint_line(&j.name)),
                element: format!("<joint name=\"{}\">", j.name),
                message: format!(
                    "<mimic joint=\"{leader}\">: no joint `{leader}` in this URDF; the joint is simulated as independent"
                ),
            });
            continue;
        }
        let mut chain = vec![j.name.as_str()];
        let mut at = leader;
        while let Some(&next) = mimic.get(at) {
            chain.push(at);
            if at == j.name || chain[..chain.len() - 1].contains(&at) {
                return Err(ctx.joint_err(
                    j,
                    format!(
                        "a mimic cycle ({}): expected each chain of <mimic> to end at a joint that mimics none",
                        chain.join(" → ")
                    ),
                ));
            }
            at = next;
        }
    }
    Ok(())
}

/// Each moving follower's chain of mimics composed down to the moving joint that mimics none; a
/// follower of a fixed joint is independent (a warning).
fn couplings(
    ctx: &Context,
    robot: &urdf_rs::Robot,
    warnings: &mut Vec<ModelWarning>,
) -> Result<Couplings, ModelError> {
    // Each follower's chain of mimics, composed down to the joint that mimics none:
    // q_f = m1 (m2 q_r + o2) + o1 = (m1 m2) q_r + (m1 o2 + o1).
    let mimic_data: BTreeMap<&str, (&str, f64, f64)> = robot
        .joints
        .iter()
        .filter_map(|j| {
            j.mimic.as_ref().map(|m| {
                (
                    j.name.as_str(),
                    (
                        m.joint.as_str(),
                        m.multiplier.unwrap_or(1.0),
                        m.offset.unwrap_or(0.0),
                    ),
                )
            })
        })
        .collect();
    let is_moving = |name: &str| {
        robot
            .joints
            .iter()
            .any(|k| k.name == name && !matches!(k.joint_type, urdf_rs::JointType::Fixed))
    };
    let mut couplings: BTreeMap<String, (String, f64, f64)> = BTreeMap::new();
    for (&follower, &(leader, m1, o1)) in &mimic_data {
        if !is_moving(follower) {
            continue;
        }
        if !is_moving(leader) {
            if robot.joints.iter().any(|k| k.name == leader) {
                warnings.push(ModelWarning {
                    location: ctx.at(ctx.joint_line(follower)),
                    element: format!("<joint name=\"{follower}\">"),
                    message: format!(
                        "<mimic joint=\"{leader}\">: `{leader}` is a fixed joint; the joint is simulated as independent"
                    ),
                });
            }
            continue;
        }
        let j = robot
            .joints
            .iter()
            .find(|k| k.name == follower)
            .expect("listed");
        if !(m1.is_finite() && o1.is_finite()) {
            return Err(ctx.joint_err(
                j,
                format!("<mimic multiplier=\"{m1}\" offset=\"{o1}\">: expected finite numbers"),
            ));
        }
        let (mut root, mut m, mut o) = (leader, m1, o1);
        while let Some(&(next, m2, o2)) = mimic_data.get(root) {
            if !is_moving(next) {
                break;
            }
            o += m * o2;
            m *= m2;
            root = next;
        }
        couplings.insert(follower.to_string(), (root.to_string(), m, o));
    }
    Ok(couplings)
}

/// The joints to lock: the options' and, with a warning, the followers of a locked leader.
fn lock_followers(
    ctx: &Context,
    options: &LoadOptions,
    couplings: &Couplings,
    warnings: &mut Vec<ModelWarning>,
) -> BTreeMap<String, f64> {
    // A follower of a locked joint is locked with it (unless it is locked itself).
    let mut locked_at = options.locked.clone();
    for (follower, (leader, m, o)) in couplings {
        if let (false, Some(&v)) = (locked_at.contains_key(follower), options.locked.get(leader)) {
            locked_at.insert(follower.clone(), m * v + o);
            warnings.push(ModelWarning {
                location: ctx.at(ctx.joint_line(follower)),
                element: format!("<joint name=\"{follower}\">"),
                message: format!(
                    "mimics `{leader}`, which is locked at {v}: locked with it at {}",
                    m * v + o
                ),
            });
        }
    }
    locked_at
}

/// The one root link (a link without a parent joint).
fn root_link(ctx: &Context, robot: &urdf_rs::Robot, tree: &Tree) -> Result<usize, ModelError> {
    let parent_joint = &tree.parent_joint;
    let roots: Vec<usize> = (0..robot.links.len())
        .filter(|&i| parent_joint[i].is_none())
        .collect();
    if roots.is_empty() {
        return Err(ModelError {
            location: ctx.at(Some(1)),
            element: "<robot>".into(),
            message: "no root link: the joints form a cycle".into(),
        });
    }
    if roots.len() > 1 {
        let names: Vec<&str> = roots
            .iter()
            .map(|&i| robot.links[i].name.as_str())
            .collect();
        return Err(ModelError {
            location: ctx.at(ctx.link_line(names[1])),
            element: format!("<link name=\"{}\">", names[1]),
            message: format!(
                "several root links ({}): expected one tree",
                names.join(", ")
            ),
        });
    }
    Ok(roots[0])
}

/// The depth-first walk's products: per link its [`Link`] (in file order, `None` until visited),
/// the bodies and moving joints in visiting order, the fixed and locked joints, the visiting order.
#[derive(Default)]
struct Walk {
    links: Vec<Option<Link>>,
    bodies: Vec<Body>,
    joints: Vec<Joint>,
    fixed_joints: Vec<String>,
    locked_joints: Vec<(String, f64)>,
    order: Vec<usize>,
}

/// One visit of the walk: (link, its body, body_from_link, parent link).
type Visit = (usize, Option<usize>, Isometry3<f64>, Option<usize>);

impl Walk {
    /// Depth-first from the root, children in file order.
    #[allow(clippy::too_many_arguments)] // the stages' products it reads
    fn run(
        &mut self,
        ctx: &Context,
        robot: &urdf_rs::Robot,
        tree: &Tree,
        root: usize,
        options: &LoadOptions,
        locked_at: &BTreeMap<String, f64>,
        couplings: &Couplings,
        warnings: &mut Vec<ModelWarning>,
    ) -> Result<(), ModelError> {
        let materials: HashMap<&str, [f64; 4]> = robot
            .materials
            .iter()
            .filter_map(|m| m.color.as_ref().map(|c| (m.name.as_str(), c.rgba.0)))
            .collect();
        self.links = vec![None; robot.links.len()];
        self.order = Vec::with_capacity(robot.links.len());
        let mut stack: Vec<Visit> = vec![(root, None, Isometry3::identity(), None)];
        while let Some(visit) = stack.pop() {
            let li = visit.0;
            self.visit_link(ctx, robot, &materials, options, visit, warnings)?;
            let mut next = Vec::new();
            for &ji in tree.children[li].iter() {
                let j = &robot.joints[ji];
                let child = tree.link_index[j.child.link.as_str()];
                next.push(self.visit_joint(ctx, j, child, visit, locked_at, couplings, warnings)?);
            }
            stack.extend(next.into_iter().rev());
        }
        Ok(())
    }

    /// A link: its mass (merged into its body's) and its visual and collision shapes.
    fn visit_link(
        &mut self,
        ctx: &Context,
        robot: &urdf_rs::Robot,
        materials: &HashMap<&str, [f64; 4]>,
        options: &LoadOptions,
        (li, body, body_from_link, parent_link): Visit,
        warnings: &mut Vec<ModelWarning>,
    ) -> Result<(), ModelError> {
        let path = ctx.path;
        let l = &robot.links[li];
        let mass = link_mass(l, path, ctx.link_line(&l.name), warnings)?;
        let shapes =
            |v: &mut Vec<Shape>, items: Vec<ShapeItem>, warnings: &mut Vec<ModelWarning>| {
                for (origin, g, color) in items {
                    v.push(Shape {
                        link_from_shape: origin,
                        geometry: geometry(
                            g,
                            path,
                            &options.package_paths,
                            &l.name,
                            ctx.link_line(&l.name),
                            warnings,
                        ),
                        color,
                    });
                }
            };
        let mut visuals = Vec::new();
        let vis_items = l
            .visual
            .iter()
            .map(|v| {
                let color = v.material.as_ref().and_then(|m| {
                    m.color
                        .as_ref()
                        .map(|c| c.rgba.0)
                        .or_else(|| materials.get(m.name.as_str()).copied())
                });
                (pose(&v.origin), &v.geometry, color)
            })
            .collect();
        shapes(&mut visuals, vis_items, warnings);
        let mut collisions = Vec::new();
        let col_items = l
            .collision
            .iter()
            .map(|c| (pose(&c.origin), &c.geometry, None))
            .collect();
        shapes(&mut collisions, col_items, warnings);
        if let Some(b) = body {
            let merged = mass.transformed(&body_from_link);
            self.bodies[b].mass = self.bodies[b].mass.combined(&merged);
        }
        self.links[li] = Some(Link {
            name: l.name.clone(),
            body,
            body_from_link,
            parent_link,
            mass,
            visuals,
            collisions,
        });
        self.order.push(li);
        Ok(())
    }

    /// The joint `j` under the visited link, and the visit of its child `c`: a fixed or locked
    /// joint merges the child into the parent's body (a locked one at its position), a moving joint
    /// makes a new body.
    #[allow(clippy::too_many_arguments)] // the joint, its parent's visit, and the stages' products
    fn visit_joint(
        &mut self,
        ctx: &Context,
        j: &urdf_rs::Joint,
        c: usize,
        (li, body, body_from_link, _): Visit,
        locked_at: &BTreeMap<String, f64>,
        couplings: &Couplings,
        warnings: &mut Vec<ModelWarning>,
    ) -> Result<Visit, ModelError> {
        let origin = pose(&j.origin);
        let kind = match j.joint_type {
            urdf_rs::JointType::Fixed => None,
            urdf_rs::JointType::Revolute => Some(JointKind::Revolute),
            urdf_rs::JointType::Continuous => Some(JointKind::Continuous),
            urdf_rs::JointType::Prismatic => Some(JointKind::Prismatic),
            ref other => {
                return Err(ctx.joint_err(j, format!("joint type {other:?} is not supported")))
            }
        };
        let locked = kind.and_then(|k| locked_at.get(&j.name).map(|&v| (k, v)));
        if let Some((kind, value)) = locked {
            let (lower, upper) = match kind {
                JointKind::Continuous => (f64::NEG_INFINITY, f64::INFINITY),
                _ => (
                    j.limit.lower.min(j.limit.upper),
                    j.limit.lower.max(j.limit.upper),
                ),
            };
            if !(value.is_finite() && value >= lower && value <= upper) {
                return Err(ctx.joint_err(
                    j,
                    format!(
                        "locked at {value}: expected a position within its limits [{lower}, {upper}]"
                    ),
                ));
            }
            let axis = Vector3::from(j.axis.xyz.0);
            let Some(axis) = Unit::try_new(axis, 1e-12) else {
                return Err(ctx.joint_err(j, "axis `xyz` is zero: expected a direction".into()));
            };
            let motion = match kind {
                JointKind::Prismatic => {
                    Isometry3::translation(axis.x * value, axis.y * value, axis.z * value)
                }
                _ => Isometry3::rotation(axis.into_inner() * value),
            };
            self.locked_joints.push((j.name.clone(), value));
            return Ok((c, body, body_from_link * origin * motion, Some(li)));
        }
        match kind {
            None => {
                self.fixed_joints.push(j.name.clone());
                Ok((c, body, body_from_link * origin, Some(li)))
            }
            Some(kind) => {
                let axis = Vector3::from(j.axis.xyz.0);
                let Some(axis) = Unit::try_new(axis, 1e-12) else {
                    return Err(ctx.joint_err(j, "axis `xyz` is zero: expected a direction".into()));
                };
                let (mut lower, mut upper) = match kind {
                    JointKind::Continuous => (f64::NEG_INFINITY, f64::INFINITY),
                    _ => (j.limit.lower, j.limit.upper),
                };
                if lower > upper {
                    warnings.push(ModelWarning {
                        location: ctx.at(ctx.joint_line(&j.name)),
                        element: format!("<joint name=\"{}\">", j.name),
                        message: format!(
                            "limit lower = {lower} > upper = {upper}: taken as [{upper}, {lower}]"
                        ),
                    });
                    std::mem::swap(&mut lower, &mut upper);
                }
                let (damping, friction) = j
                    .dynamics
                    .as_ref()
                    .map_or((0.0, 0.0), |d| (d.damping, d.friction));
                self.joints.push(Joint {
                    name: j.name.clone(),
                    kind,
                    axis,
                    lower,
                    upper,
                    effort: j.limit.effort,
                    velocity: j.limit.velocity,
                    damping,
                    friction,
                    mimic: j
                        .mimic
                        .as_ref()
                        .filter(|_| !couplings.contains_key(&j.name))
                        .map(|m| m.joint.clone()),
                    parent_link: j.parent.link.clone(),
                    child_link: j.child.link.clone(),
                });
                self.bodies.push(Body {
                    name: j.child.link.clone(),
                    parent: body,
                    parent_from_joint: body_from_link * origin,
                    mass: MassProperties::zero(),
                    joint: BodyJoint {
                        name: j.name.clone(),
                        kind,
                        axis,
                        dof: 0,
                        multiplier: 1.0,
                        offset: 0.0,
                        follower: false,
                    },
                });
                Ok((
                    c,
                    Some(self.bodies.len() - 1),
                    Isometry3::identity(),
                    Some(li),
                ))
            }
        }
    }
}

/// Every link was reached from the root, and every locked joint named by the options is a moving
/// joint that the walk locked.
fn check_reached(
    ctx: &Context,
    robot: &urdf_rs::Robot,
    options: &LoadOptions,
    walk: &Walk,
) -> Result<(), ModelError> {
    let (order, links, locked_joints) = (&walk.order, &walk.links, &walk.locked_joints);
    if order.len() != robot.links.len() {
        let missing: Vec<&str> = (0..robot.links.len())
            .filter(|i| links[*i].is_none())
            .map(|i| robot.links[i].name.as_str())
            .collect();
        return Err(ModelError {
            location: ctx.at(ctx.link_line(missing[0])),
            element: format!("<link name=\"{}\">", missing[0]),
            message: format!(
                "links {} are not reachable from the root: the joints form a cycle",
                missing.join(", ")
            ),
        });
    }
    for name in options.locked.keys() {
        if !locked_joints.iter().any(|(n, _)| n == name) {
            let moving: Vec<&str> = robot
                .joints
                .iter()
                .filter(|j| !matches!(j.joint_type, urdf_rs::JointType::Fixed))
                .map(|j| j.name.as_str())
                .collect();
            return Err(ModelError {
                location: ctx.at(ctx.joint_line(name)),
                element: format!("locked joint `{name}`"),
                message: format!(
                    "not a moving joint of this URDF: expected one of {}",
                    moving.join(", ")
                ),
            });
        }
    }
    Ok(())
}

/// The moving joints (one per body) split into degrees of freedom and mimic followers.
fn split_dofs(
    moving: Vec<Joint>,
    bodies: &mut [Body],
    couplings: &Couplings,
) -> (Vec<Joint>, Vec<MimicJoint>) {
    let mut joints = Vec::new();
    let mut mimic_joints = Vec::new();
    for (b, j) in moving.iter().enumerate() {
        if !couplings.contains_key(&j.name) {
            bodies[b].joint.dof = joints.len();
            joints.push(j.clone());
        }
    }
    for (b, j) in moving.iter().enumerate() {
        let Some((leader, m, o)) = couplings.get(&j.name) else {
            continue;
        };
        let dof = joints
            .iter()
            .position(|k| k.name == *leader)
            .expect("a coupled follower's leader is a moving joint that is not locked");
        bodies[b].joint.dof = dof;
        bodies[b].joint.multiplier = *m;
        bodies[b].joint.offset = *o;
        bodies[b].joint.follower = true;
        mimic_joints.push(MimicJoint {
            joint: j.clone(),
            leader: leader.clone(),
            multiplier: *m,
            offset: *o,
            body: b,
        });
    }
    (joints, mimic_joints)
}

/// A body is created when its parent link is visited, after that link's own body: a parent body
/// always precedes its children. A massless moving body is fine when its subtree has mass (a
/// virtual link between two joints); a massless leaf would make the dynamics singular, and is
/// refused unless the model is only drawn (`drawn_only`: a warning).
fn check_masses(
    ctx: &Context,
    bodies: &[Body],
    drawn_only: bool,
    warnings: &mut Vec<ModelWarning>,
) -> Result<(), ModelError> {
    let mut subtree_mass: Vec<f64> = bodies.iter().map(|b| b.mass.mass).collect();
    for b in (0..bodies.len()).rev() {
        if let Some(p) = bodies[b].parent {
            subtree_mass[p] += subtree_mass[b];
        }
    }
    for (b, body) in bodies.iter().enumerate() {
        if body.mass.mass > 0.0 {
            continue;
        }
        let location = ctx.at(ctx.link_line(&body.name));
        let element = format!("<link name=\"{}\">", body.name);
        if subtree_mass[b] <= 0.0 && drawn_only {
            warnings.push(ModelWarning {
                location,
                element,
                message: format!(
                    "moves with joint `{}` but neither it nor the links it carries have mass: drawn, but it could not be simulated",
                    body.joint.name
                ),
            });
            continue;
        }
        if subtree_mass[b] <= 0.0 {
            return Err(ModelError {
                location,
                element,
                message: format!(
                    "moves with joint `{}` but neither it nor the links it carries have mass: expected a positive <mass value>, or lock the joint (`[locked]` in actuators.toml)",
                    body.joint.name
                ),
            });
        }
        warnings.push(ModelWarning {
            location,
            element,
            message: format!("massless link moved by joint `{}`; the links it carries give the joint its inertia", body.joint.name),
        });
    }
    Ok(())
}

fn link_mass(
    l: &urdf_rs::Link,
    path: &Path,
    line: Option<u32>,
    warnings: &mut Vec<ModelWarning>,
) -> Result<MassProperties, ModelError> {
    let i = &l.inertial;
    let element = format!("<link name=\"{}\">", l.name);
    let location = Location {
        file: path.to_path_buf(),
        line,
    };
    if i.mass.value < 0.0 {
        return Err(ModelError {
            location,
            element,
            message: format!("<mass value=\"{}\">: expected a mass ≥ 0", i.mass.value),
        });
    }
    let t = &i.inertia;
    let inertia = Matrix3::new(
        t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz,
    );
    if i.mass.value > 0.0 {
        let eig = SymmetricEigen::new(inertia).eigenvalues;
        let (a, b, c) = (eig[0], eig[1], eig[2]);
        let scale = a.abs().max(b.abs()).max(c.abs()).max(1e-300);
        let tol = 1e-9 * scale;
        if a <= 0.0 || b <= 0.0 || c <= 0.0 {
            warnings.push(ModelWarning {
                location: location.clone(),
                element: element.clone(),
                message: format!("inertia is not positive definite (principal moments {a:.3e}, {b:.3e}, {c:.3e}); kept as written"),
            });
        } else if a + b < c - tol || a + c < b - tol || b + c < a - tol {
            warnings.push(ModelWarning {
                location,
                element,
                message: format!("principal moments {a:.3e}, {b:.3e}, {c:.3e} break the triangle inequality; kept as written"),
            });
        }
    }
    let origin = pose(&i.origin);
    let r = origin.rotation.to_rotation_matrix();
    Ok(MassProperties {
        mass: i.mass.value,
        com: origin.translation.vector,
        inertia_com: r.matrix() * inertia * r.matrix().transpose(),
    })
}

fn geometry(
    g: &urdf_rs::Geometry,
    urdf: &Path,
    packages: &PackagePaths,
    link: &str,
    line: Option<u32>,
    warnings: &mut Vec<ModelWarning>,
) -> Geometry {
    match g {
        urdf_rs::Geometry::Box { size } => Geometry::Box {
            size: Vector3::from(size.0),
        },
        urdf_rs::Geometry::Cylinder { radius, length } => Geometry::Cylinder {
            radius: *radius,
            length: *length,
        },
        urdf_rs::Geometry::Capsule { radius, length } => Geometry::Capsule {
            radius: *radius,
            length: *length,
        },
        urdf_rs::Geometry::Sphere { radius } => Geometry::Sphere { radius: *radius },
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let path = packages.resolve(filename, urdf);
            if path.is_none() {
                warnings.push(ModelWarning {
                    location: Location {
                        file: urdf.to_path_buf(),
                        line,
                    },
                    element: format!("<link name=\"{link}\">"),
                    message: format!("mesh `{filename}` not found (looked in --package-path, ROS_PACKAGE_PATH and the URDF's folders); it matters only for rendering"),
                });
            }
            Geometry::Mesh {
                uri: filename.clone(),
                path,
                scale: scale.map_or(Vector3::new(1.0, 1.0, 1.0), |s| Vector3::from(s.0)),
            }
        }
    }
}
