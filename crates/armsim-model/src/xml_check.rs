//! A light XML pass before urdf-rs: it knows where every element is, so errors carry `file:line`
//! and the element (urdf-rs reports neither). It also removes `<texture/>` elements without a
//! filename (which break urdf-rs) and refuses xacro leftovers.

use std::collections::HashMap;
use std::path::Path;

use roxmltree::{Document, Node};

use crate::error::{Location, ModelError, ModelWarning};

/// What the pass learned about the file.
#[derive(Debug, Default)]
pub(crate) struct XmlFacts {
    /// Line of each `<link name>`.
    pub link_lines: HashMap<String, u32>,
    /// Line of each `<joint name>`.
    pub joint_lines: HashMap<String, u32>,
    /// The text to hand to urdf-rs (textures without filename removed).
    pub sanitized: String,
    /// Warnings found on the way.
    pub warnings: Vec<ModelWarning>,
}

fn describe(node: Node) -> String {
    let tag = node.tag_name();
    let prefix = match tag.namespace() {
        Some(ns) if ns.contains("xacro") => "xacro:",
        _ => "",
    };
    match node.attribute("name") {
        Some(n) => format!("<{prefix}{} name=\"{n}\">", tag.name()),
        None => format!("<{prefix}{}>", tag.name()),
    }
}

/// The number of floats each numeric attribute must hold, by (element, attribute).
fn arity(element: &str, attribute: &str) -> Option<usize> {
    Some(match (element, attribute) {
        ("origin", "xyz" | "rpy") => 3,
        ("axis", "xyz") => 3,
        ("mass", "value") => 1,
        ("inertia", "ixx" | "ixy" | "ixz" | "iyy" | "iyz" | "izz") => 1,
        ("limit", "lower" | "upper" | "effort" | "velocity") => 1,
        ("dynamics", "damping" | "friction") => 1,
        ("box", "size") => 3,
        ("cylinder" | "capsule", "radius" | "length") => 1,
        ("sphere", "radius") => 1,
        ("mesh", "scale") => 3,
        ("color", "rgba") => 4,
        ("mimic", "multiplier" | "offset") => 1,
        _ => return None,
    })
}

/// Attributes an element must carry, by (element, its parent element).
const REQUIRED: &[(&str, &str, &[&str])] = &[
    ("mass", "inertial", &["value"]),
    (
        "inertia",
        "inertial",
        &["ixx", "ixy", "ixz", "iyy", "iyz", "izz"],
    ),
    ("box", "geometry", &["size"]),
    ("cylinder", "geometry", &["radius", "length"]),
    ("sphere", "geometry", &["radius"]),
    ("mesh", "geometry", &["filename"]),
    ("parent", "joint", &["link"]),
    ("child", "joint", &["link"]),
];

/// The deepest element nesting accepted. A URDF is at most about 6 deep (robot, link, visual,
/// geometry, mesh); the parsers below recurse per level, so a pathological file could overflow the
/// stack.
pub const MAX_XML_DEPTH: usize = 256;

/// The first line at which elements nest deeper than `limit`, scanning tags without parsing
/// (comments, CDATA, processing instructions and quoted attribute values are skipped).
fn too_deep(text: &str, limit: usize) -> Option<u32> {
    let b = text.as_bytes();
    let (mut i, mut depth, mut line) = (0usize, 0usize, 1u32);
    let skip_to = |from: usize, end: &[u8]| -> usize {
        b[from..]
            .windows(end.len())
            .position(|w| w == end)
            .map_or(b.len(), |p| from + p + end.len())
    };
    while i < b.len() {
        match b[i] {
            b'\n' => {
                line += 1;
                i += 1;
            }
            b'<' => {
                let end = if b[i..].starts_with(b"<!--") {
                    skip_to(i, b"-->")
                } else if b[i..].starts_with(b"<![CDATA[") {
                    skip_to(i, b"]]>")
                } else if b[i..].starts_with(b"<?") {
                    skip_to(i, b"?>")
                } else if b[i..].starts_with(b"<!") || b[i..].starts_with(b"</") {
                    if b[i..].starts_with(b"</") {
                        depth = depth.saturating_sub(1);
                    }
                    skip_to(i, b">")
                } else {
                    let mut j = i + 1;
                    let mut quote = None;
                    while j < b.len() {
                        match (quote, b[j]) {
                            (None, b'"' | b'\'') => quote = Some(b[j]),
                            (Some(q), c) if c == q => quote = None,
                            (None, b'>') => break,
                            _ => {}
                        }
                        j += 1;
                    }
                    if j > 0 && j < b.len() && b[j - 1] != b'/' {
                        depth += 1;
                        if depth > limit {
                            return Some(line);
                        }
                    }
                    j + 1
                };
                line += b[i..end.min(b.len())]
                    .iter()
                    .filter(|c| **c == b'\n')
                    .count() as u32;
                i = end;
            }
            _ => i += 1,
        }
    }
    None
}

///
/// A single walk over the XML tree checking each element as it passes, after the checks on the text
/// (`prologue`) and on the document (`refuse_non_urdf`); the per-element checks that share the walk's
/// state (lines, maps, cuts) are the arms of one match.
// Long: see above; the walk's state is shared by every arm.
pub(crate) fn check(text: &str, file: &Path) -> Result<XmlFacts, ModelError> {
    let err = |line: Option<u32>, element: &str, message: String| ModelError {
        location: Location {
            file: file.to_path_buf(),
            line,
        },
        element: element.to_string(),
        message,
    };
    let (declared, early_warnings) = prologue(text, file, &err)?;
    let text = declared.as_deref().unwrap_or(text);
    let doc = Document::parse(text).map_err(|e| {
        let pos = e.pos();
        err(Some(pos.row), "XML", format!("not well-formed XML: {e}"))
    })?;
    let line_of = |n: Node| doc.text_pos_at(n.range().start).row;
    let root = doc.root_element();
    refuse_non_urdf(&doc, root, &err)?;
    let mut facts = XmlFacts {
        warnings: early_warnings,
        ..XmlFacts::default()
    };
    // Byte ranges of the text to replace before urdf-rs reads it (removed where the string is empty).
    let mut edits: Vec<(std::ops::Range<usize>, String)> = Vec::new();
    let warn = |facts: &mut XmlFacts, n: Node, line: u32, message: String| {
        facts.warnings.push(warning(file, n, line, message));
    };
    for n in root.descendants().filter(|n| n.is_element()) {
        let name = n.tag_name().name();
        let line = line_of(n);
        check_attributes(n, line, file, &mut facts, &mut edits, &err)?;
        match name {
            "link" | "joint" if n.parent_element() == Some(root) => {
                let Some(id) = n.attribute("name") else {
                    return Err(err(
                        Some(line),
                        &describe(n),
                        "missing attribute `name`".into(),
                    ));
                };
                let map = if name == "link" {
                    &mut facts.link_lines
                } else {
                    &mut facts.joint_lines
                };
                if let Some(first) = map.insert(id.to_string(), line) {
                    return Err(err(
                        Some(line),
                        &describe(n),
                        format!("a second {name} named `{id}` (the first is on line {first})"),
                    ));
                }
                if name == "joint" {
                    check_joint(n, line, &err)?;
                }
            }
            "texture" if n.attribute("filename").is_none() => {
                warn(
                    &mut facts,
                    n,
                    line,
                    "a <texture/> without filename: ignored".into(),
                );
                edits.push((n.range(), String::new()));
            }
            // pybullet's own geometries: the visual or collision that holds one is dropped.
            "plane" | "cdf"
                if n.parent_element()
                    .is_some_and(|p| p.tag_name().name() == "geometry") =>
            {
                if let Some(shape) = n.parent_element().and_then(|g| g.parent_element()) {
                    warn(
                        &mut facts,
                        shape,
                        line,
                        format!(
                            "a <{name}> geometry (pybullet's, not URDF's): this {} is ignored",
                            shape.tag_name().name()
                        ),
                    );
                    edits.push((shape.range(), String::new()));
                }
            }
            // A <material> inside <geometry> (pybullet's racecar): moved after the geometry, where it
            // belongs, or dropped where the visual has its own.
            "material"
                if n.parent_element()
                    .is_some_and(|p| p.tag_name().name() == "geometry") =>
            {
                let geometry = n.parent_element().expect("checked");
                let own = geometry
                    .parent_element()
                    .is_some_and(|v| v.children().any(|c| c.has_tag_name("material")));
                warn(
                    &mut facts,
                    n,
                    line,
                    if own {
                        "a <material> inside <geometry>, beside the visual's own: ignored".into()
                    } else {
                        "a <material> inside <geometry>: read as the visual's".into()
                    },
                );
                edits.push((n.range(), String::new()));
                if !own {
                    let end = geometry.range().end;
                    edits.push((end..end, text[n.range()].to_string()));
                }
            }
            "axis"
                if n.parent_element().is_some_and(|p| {
                    p.tag_name().name() == "joint"
                        && p.children().find(|c| c.has_tag_name("axis")) != Some(n)
                }) =>
            {
                warn(
                    &mut facts,
                    n,
                    line,
                    "a second <axis> in this joint: the first is used".into(),
                );
                edits.push((n.range(), String::new()));
            }
            _ => {}
        }
    }
    let sanitized = apply_edits(text, edits);
    facts.sanitized = sanitized;
    Ok(facts)
}

/// The checks before the XML is parsed: not too deep, not empty; an XML declaration after leading
/// blank lines (Pinocchio accepts it; XML does not) blanked, with the lines kept, and a warning. The
/// text to parse where it changed, and the warnings so far.
fn prologue(
    text: &str,
    file: &Path,
    err: &dyn Fn(Option<u32>, &str, String) -> ModelError,
) -> Result<(Option<String>, Vec<ModelWarning>), ModelError> {
    if let Some(line) = too_deep(text, MAX_XML_DEPTH) {
        return Err(err(
            Some(line),
            "element",
            format!("elements nested deeper than {MAX_XML_DEPTH} levels: not a URDF"),
        ));
    }
    if text.trim().is_empty() {
        return Err(err(
            Some(1),
            "file",
            "the file is empty: expected a <robot> element".into(),
        ));
    }
    let mut early_warnings = Vec::new();
    let declared = match text.trim_start().strip_prefix("<?xml") {
        Some(_) if text.len() != text.trim_start().len() => {
            let start = text.len() - text.trim_start().len();
            let end = text[start..]
                .find("?>")
                .map_or(text.len(), |e| start + e + 2);
            let blank: String = text[start..end]
                .chars()
                .map(|c| if c == '\n' { '\n' } else { ' ' })
                .collect();
            early_warnings.push(ModelWarning {
                location: Location {
                    file: file.to_path_buf(),
                    line: Some(text[..start].matches('\n').count() as u32 + 1),
                },
                element: "<?xml?>".into(),
                message: "an XML declaration after the start of the file: ignored".into(),
            });
            Some(format!("{}{blank}{}", &text[..start], &text[end..]))
        }
        _ => None,
    };
    Ok((declared, early_warnings))
}

/// A xacro file (an unexpanded `${...}` or a xacro element) or a root other than `<robot>`.
fn refuse_non_urdf(
    doc: &Document,
    root: Node,
    err: &dyn Fn(Option<u32>, &str, String) -> ModelError,
) -> Result<(), ModelError> {
    let line_of = |n: Node| doc.text_pos_at(n.range().start).row;
    // `${...}` in an attribute or text (comments do not count) is an unexpanded xacro expression.
    for n in doc.descendants() {
        let hit = if n.is_element() {
            n.attributes().any(|a| a.value().contains("${"))
        } else {
            n.is_text() && n.text().is_some_and(|t| t.contains("${"))
        };
        if hit {
            return Err(err(
                Some(line_of(n)),
                "xacro",
                "`${...}` found: this is a xacro file; armsim does not expand xacro, run `xacro FILE > robot.urdf` first".into(),
            ));
        }
    }
    for n in doc.descendants().filter(|n| n.is_element()) {
        let xacro_ns = n
            .tag_name()
            .namespace()
            .is_some_and(|ns| ns.contains("xacro"));
        if xacro_ns || n.tag_name().name().starts_with("xacro:") {
            return Err(err(
                Some(line_of(n)),
                &describe(n),
                "a xacro element: armsim does not expand xacro, run `xacro FILE > robot.urdf` first".into(),
            ));
        }
    }
    if root.tag_name().name() != "robot" {
        return Err(err(
            Some(line_of(root)),
            &describe(root),
            "expected the root element <robot>".into(),
        ));
    }
    Ok(())
}

/// One element's attributes: a mesh's four-number scale cut to three (a warning and an edit), every
/// numeric attribute of the right arity, and the attributes URDF requires.
fn check_attributes(
    n: Node,
    line: u32,
    file: &Path,
    facts: &mut XmlFacts,
    edits: &mut Vec<(std::ops::Range<usize>, String)>,
    err: &dyn Fn(Option<u32>, &str, String) -> ModelError,
) -> Result<(), ModelError> {
    let name = n.tag_name().name();
    let warn = |facts: &mut XmlFacts, n: Node, line: u32, message: String| {
        facts.warnings.push(warning(file, n, line, message));
    };
    for a in n.attributes() {
        if name == "mesh" && a.name() == "scale" {
            let parts: Vec<&str> = a.value().split_whitespace().collect();
            if parts.len() == 4
                && parts
                    .iter()
                    .all(|p| p.parse::<f64>().is_ok_and(f64::is_finite))
            {
                warn(
                    facts,
                    n,
                    line,
                    format!(
                        "`scale` = \"{}\" has four numbers: the first three are used",
                        a.value()
                    ),
                );
                edits.push((a.range_value(), parts[..3].join(" ")));
                continue;
            }
        }
        if let Some(k) = arity(name, a.name()) {
            let parts: Vec<&str> = a.value().split_whitespace().collect();
            let ok = parts.len() == k
                && parts
                    .iter()
                    .all(|p| p.parse::<f64>().is_ok_and(f64::is_finite));
            if !ok {
                let expected = match k {
                    1 => "one finite number".to_string(),
                    k => format!("{k} finite numbers separated by spaces"),
                };
                return Err(err(
                    Some(line),
                    &describe(n),
                    format!(
                        "attribute `{}` = \"{}\": expected {expected}",
                        a.name(),
                        a.value()
                    ),
                ));
            }
        }
    }
    for (el, parent, attrs) in REQUIRED {
        if name == *el
            && n.parent_element()
                .is_some_and(|p| p.tag_name().name() == *parent)
        {
            for a in *attrs {
                if n.attribute(*a).is_none() {
                    return Err(err(
                        Some(line),
                        &describe(n),
                        format!("missing attribute `{a}`"),
                    ));
                }
            }
        }
    }
    Ok(())
}

/// `text` with the edits made (removed where the string is empty), in order; an edit nested inside
/// one already made (a <texture/> inside a <texture/>) is gone with it.
fn apply_edits(text: &str, mut edits: Vec<(std::ops::Range<usize>, String)>) -> String {
    let mut sanitized = String::with_capacity(text.len());
    let mut at = 0;
    edits.sort_by_key(|(r, _)| r.start);
    for (r, with) in edits {
        if r.start < at {
            continue;
        }
        sanitized.push_str(&text[at..r.start]);
        sanitized.push_str(&with);
        at = r.end;
    }
    sanitized.push_str(&text[at..]);
    sanitized
}

/// A warning about element `n` on `line` of `file`.
fn warning(file: &Path, n: Node, line: u32, message: String) -> ModelWarning {
    ModelWarning {
        location: Location {
            file: file.to_path_buf(),
            line: Some(line),
        },
        element: describe(n),
        message,
    }
}

fn check_joint(
    n: Node,
    line: u32,
    err: &dyn Fn(Option<u32>, &str, String) -> ModelError,
) -> Result<(), ModelError> {
    let what = describe(n);
    let Some(kind) = n.attribute("type") else {
        return Err(err(Some(line), &what, "missing attribute `type`".into()));
    };
    match kind {
        "revolute" | "continuous" | "prismatic" | "fixed" => {}
        "floating" | "planar" | "spherical" => {
            return Err(err(
                Some(line),
                &what,
                format!("joint type `{kind}` is not supported: expected revolute, continuous, prismatic or fixed"),
            ))
        }
        other => {
            return Err(err(
                Some(line),
                &what,
                format!("unknown joint type `{other}`: expected revolute, continuous, prismatic or fixed"),
            ))
        }
    }
    for child in ["parent", "child"] {
        let found = n
            .children()
            .any(|c| c.has_tag_name(child) && c.attribute("link").is_some());
        if !found {
            return Err(err(
                Some(line),
                &what,
                format!("missing <{child} link=\"...\"/>"),
            ));
        }
    }
    if matches!(kind, "revolute" | "prismatic") && !n.children().any(|c| c.has_tag_name("limit")) {
        return Err(err(
            Some(line),
            &what,
            format!("a {kind} joint needs <limit lower upper effort velocity/>"),
        ));
    }
    Ok(())
}
