//! URDF → [`Model`]: urdf-rs for the standard elements, a second pass with roxmltree for what urdf-rs
//! drops (whether an `<inertial>` exists at all, Drake's `<transmission>` rotor inertia and gear ratio).
//!
//! urdf-rs 0.10 keeps only `<link>`, `<joint>` and `<material>` children of `<robot>`; unknown elements
//! (`<transmission>`, `<gazebo>`, `drake:*`) and unknown attributes (e.g. the Panda's `mu_viscous`) are
//! silently ignored, and a missing `<inertial>` becomes a zero inertial, which is why the second pass
//! exists.

use std::collections::{HashMap, HashSet};

use crate::error::DynamicsError;
use crate::model::{AxisKind, Body, ChainSpec, Friction, JointKind, Model, Payload, check_inertia};
use crate::spatial::{M3, SpatialInertia, V3, rpy};

/// What urdf-rs does not keep.
struct Extras {
    /// Links that carry an `<inertial>` element.
    has_inertial: HashSet<String>,
    /// Armature per joint name from `<transmission>` (`rotor_inertia · gear_ratio²`).
    armature: HashMap<String, f64>,
}

fn xml_pass(xml: &str) -> Result<Extras, DynamicsError> {
    let doc = roxmltree::Document::parse(xml).map_err(|e| {
        let pos = e.pos();
        DynamicsError::Xml {
            message: e.to_string(),
            line: pos.row,
            column: pos.col,
        }
    })?;
    let root = doc.root_element();
    let mut has_inertial = HashSet::new();
    let mut armature = HashMap::new();
    for node in root.children().filter(|n| n.is_element()) {
        match node.tag_name().name() {
            "link"
                if node
                    .children()
                    .any(|c| c.is_element() && c.tag_name().name() == "inertial") =>
            {
                has_inertial.insert(node.attribute("name").unwrap_or_default().to_string());
            }
            "transmission" => {
                let joint = node
                    .children()
                    .find(|c| c.is_element() && c.tag_name().name() == "joint")
                    .and_then(|c| c.attribute("name"));
                let Some(joint) = joint else { continue };
                let mut rotor = None;
                let mut ratio = None;
                for d in node.descendants().filter(|d| d.is_element()) {
                    let value = || -> Result<f64, DynamicsError> {
                        let raw = d.attribute("value").unwrap_or("");
                        raw.trim()
                            .parse::<f64>()
                            .map_err(|_| DynamicsError::InvalidValue {
                                what: format!(
                                    "<{}> of joint `{joint}` (text `{raw}`, line {})",
                                    d.tag_name().name(),
                                    doc.text_pos_at(d.range().start).row
                                ),
                                value: f64::NAN,
                            })
                    };
                    match d.tag_name().name() {
                        "rotor_inertia" => rotor = Some(value()?),
                        "gear_ratio" => ratio = Some(value()?),
                        _ => {}
                    }
                }
                if let Some(r) = rotor {
                    let g = ratio.unwrap_or(1.0);
                    let a = r * g * g;
                    if !a.is_finite() || a < 0.0 {
                        return Err(DynamicsError::InvalidValue {
                            what: format!(
                                "armature (rotor_inertia·gear_ratio²) of joint `{joint}`"
                            ),
                            value: a,
                        });
                    }
                    armature.insert(joint.to_string(), a);
                }
            }
            _ => {}
        }
    }
    Ok(Extras {
        has_inertial,
        armature,
    })
}

fn pose(p: &urdf_rs::Pose) -> (M3, V3) {
    (
        rpy(p.rpy[0], p.rpy[1], p.rpy[2]),
        V3::new(p.xyz[0], p.xyz[1], p.xyz[2]),
    )
}

/// `(r1, p1) ∘ (r2, p2)`.
fn compose(a: &(M3, V3), b: &(M3, V3)) -> (M3, V3) {
    (a.0 * b.0, a.0 * b.1 + a.1)
}

/// Any joint that moves (unsupported kinds included, so that they are reported as unsupported rather
/// than silently skipped when choosing the default tip).
fn is_movable(t: &urdf_rs::JointType) -> bool {
    !matches!(t, urdf_rs::JointType::Fixed)
}

fn type_name(t: &urdf_rs::JointType) -> &'static str {
    match t {
        urdf_rs::JointType::Revolute => "revolute",
        urdf_rs::JointType::Continuous => "continuous",
        urdf_rs::JointType::Prismatic => "prismatic",
        urdf_rs::JointType::Fixed => "fixed",
        urdf_rs::JointType::Floating => "floating",
        urdf_rs::JointType::Planar => "planar",
        urdf_rs::JointType::Spherical => "spherical",
    }
}

fn axis_kind(a: &V3) -> AxisKind {
    let eq = |b: V3| (a - b).amax() == 0.0;
    if eq(V3::x()) {
        AxisKind::X
    } else if eq(V3::y()) {
        AxisKind::Y
    } else if eq(V3::z()) {
        AxisKind::Z
    } else if eq(-V3::x()) {
        AxisKind::NegX
    } else if eq(-V3::y()) {
        AxisKind::NegY
    } else if eq(-V3::z()) {
        AxisKind::NegZ
    } else {
        AxisKind::General
    }
}

/// Builds the model. See [`Model::from_urdf_str_with`] for the rules.
pub(crate) fn build(xml: &str, spec: &ChainSpec) -> Result<Model, DynamicsError> {
    let extras = xml_pass(xml)?;
    let robot = urdf_rs::read_from_string(xml).map_err(|e| DynamicsError::Urdf {
        message: e.to_string(),
    })?;
    let tree = LinkTree::of(&robot)?;
    let ends = chain_ends(&robot, &tree, spec)?;
    let chain = chain_bodies(&robot, &ends.path, &extras)?;
    let nv = chain.bodies.len();
    if nv == 0 {
        return Err(DynamicsError::NoActuatedJoints {
            base: ends.base_name,
            tip: ends.tip_name,
        });
    }
    check_inertials(&robot, &extras)?;
    let inertias = lump_inertias(&robot, &tree, ends.base, &chain, &extras)?;
    let Chain {
        bodies,
        joint_names,
        link_names,
        kinds,
        lower,
        upper,
        vel,
        eff,
        visc,
        coul,
        arm,
        tool: (tool_rot, tool_pos),
        ..
    } = chain;
    let last_inertia = inertias[nv - 1];
    Ok(Model {
        name: robot.name.clone(),
        nq: nv,
        nv,
        joint_names,
        link_names,
        base_link: ends.base_name,
        tip_link: ends.tip_name,
        joint_kinds: kinds,
        lower,
        upper,
        velocity_limit: vel,
        effort_limit: eff,
        viscous: visc,
        coulomb: coul,
        armature: arm,
        friction: Friction::default(),
        bodies,
        inertias,
        last_inertia,
        tool_rot,
        tool_pos,
        payload: Payload::default(),
        gravity: V3::new(0.0, 0.0, -9.81),
    })
}

/// The links and joints of a URDF as a tree (checked: every joint names known links, no link has two
/// parents, no cycle).
struct LinkTree<'a> {
    /// Link index by name.
    link_index: HashMap<&'a str, usize>,
    /// Per link, the joint whose child it is.
    parent_joint: Vec<Option<usize>>,
    /// Per link, the joints whose parent it is.
    child_joints: Vec<Vec<usize>>,
    /// The links without a parent joint.
    roots: Vec<usize>,
}

impl<'a> LinkTree<'a> {
    fn of(robot: &'a urdf_rs::Robot) -> Result<Self, DynamicsError> {
        let link_index: HashMap<&str, usize> = robot
            .links
            .iter()
            .enumerate()
            .map(|(i, l)| (l.name.as_str(), i))
            .collect();
        let nl = robot.links.len();
        let mut parent_joint: Vec<Option<usize>> = vec![None; nl];
        let mut child_joints: Vec<Vec<usize>> = vec![Vec::new(); nl];
        for (ji, j) in robot.joints.iter().enumerate() {
            let p = *link_index.get(j.parent.link.as_str()).ok_or_else(|| {
                DynamicsError::UnknownLink {
                    link: j.parent.link.clone(),
                    referenced_by: format!("joint `{}` (parent)", j.name),
                }
            })?;
            let c = *link_index.get(j.child.link.as_str()).ok_or_else(|| {
                DynamicsError::UnknownLink {
                    link: j.child.link.clone(),
                    referenced_by: format!("joint `{}` (child)", j.name),
                }
            })?;
            if let Some(prev) = parent_joint[c] {
                return Err(DynamicsError::Loop {
                    link: j.child.link.clone(),
                    joints: vec![robot.joints[prev].name.clone(), j.name.clone()],
                });
            }
            parent_joint[c] = Some(ji);
            child_joints[p].push(ji);
        }
        // Every link must be reachable from a root; otherwise the joints form a cycle.
        let roots: Vec<usize> = (0..nl).filter(|&l| parent_joint[l].is_none()).collect();
        let mut seen = vec![false; nl];
        let mut stack = roots.clone();
        while let Some(l) = stack.pop() {
            seen[l] = true;
            for &j in &child_joints[l] {
                let c = link_index[robot.joints[j].child.link.as_str()];
                stack.push(c);
            }
        }
        if let Some(l) = (0..nl).find(|&l| !seen[l]) {
            // walk up until a link repeats to report the cycle
            let mut joints = Vec::new();
            let mut cur = l;
            let mut visited = HashSet::new();
            while visited.insert(cur) {
                let j = parent_joint[cur].expect("unreachable link has a parent");
                joints.push(robot.joints[j].name.clone());
                cur = link_index[robot.joints[j].parent.link.as_str()];
            }
            return Err(DynamicsError::Loop {
                link: robot.links[cur].name.clone(),
                joints,
            });
        }
        Ok(LinkTree {
            link_index,
            parent_joint,
            child_joints,
            roots,
        })
    }
}

/// The ends of the chain and the joints between them.
struct ChainEnds {
    base: usize,
    base_name: String,
    tip_name: String,
    /// The joints from base to tip.
    path: Vec<usize>,
}

/// The base and tip links the specification names (or the defaults) and the path between them.
fn chain_ends(
    robot: &urdf_rs::Robot,
    tree: &LinkTree,
    spec: &ChainSpec,
) -> Result<ChainEnds, DynamicsError> {
    let LinkTree {
        link_index,
        parent_joint,
        child_joints,
        roots,
    } = tree;
    let child_of = |j: usize| link_index[robot.joints[j].child.link.as_str()];
    let base = match &spec.base {
        Some(b) => *link_index
            .get(b.as_str())
            .ok_or_else(|| DynamicsError::UnknownLink {
                link: b.clone(),
                referenced_by: "the chain specification (base)".into(),
            })?,
        None => match roots.as_slice() {
            [r] => *r,
            _ => {
                return Err(DynamicsError::MultipleRoots {
                    roots: roots.iter().map(|&r| robot.links[r].name.clone()).collect(),
                });
            }
        },
    };
    let base_name = robot.links[base].name.clone();

    // Path (list of joints) from base to a link, if the link is below base.
    let path_to = |link: usize| -> Option<Vec<usize>> {
        let mut joints = Vec::new();
        let mut cur = link;
        while cur != base {
            let j = parent_joint[cur]?;
            joints.push(j);
            cur = link_index[robot.joints[j].parent.link.as_str()];
        }
        joints.reverse();
        Some(joints)
    };

    let tip = match &spec.tip {
        Some(t) => *link_index
            .get(t.as_str())
            .ok_or_else(|| DynamicsError::UnknownLink {
                link: t.clone(),
                referenced_by: "the chain specification (tip)".into(),
            })?,
        None => default_tip(robot, base, child_joints, &child_of, &path_to)?,
    };
    let tip_name = robot.links[tip].name.clone();
    let path = path_to(tip).ok_or_else(|| DynamicsError::NotDescendant {
        base: base_name.clone(),
        tip: tip_name.clone(),
    })?;
    Ok(ChainEnds {
        base,
        base_name,
        tip_name,
        path,
    })
}

/// The actuated joints of the chain with their limits and friction, and the tool frame.
struct Chain {
    bodies: Vec<Body>,
    joint_names: Vec<String>,
    link_names: Vec<String>,
    kinds: Vec<JointKind>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    vel: Vec<f64>,
    eff: Vec<f64>,
    visc: Vec<f64>,
    coul: Vec<f64>,
    arm: Vec<f64>,
    /// Body index of each actuated joint on the chain, by joint index.
    chain_joint_body: HashMap<usize, usize>,
    /// Pose of the tip in the last body's frame (the fixed joints after the last actuated one).
    tool: (M3, V3),
}

/// The bodies along `path`: fixed joints are merged into the next actuated one.
fn chain_bodies(
    robot: &urdf_rs::Robot,
    path: &[usize],
    extras: &Extras,
) -> Result<Chain, DynamicsError> {
    let mut bodies = Vec::new();
    let mut joint_names = Vec::new();
    let mut link_names = Vec::new();
    let mut kinds = Vec::new();
    let (mut lower, mut upper, mut vel, mut eff, mut visc, mut coul, mut arm) =
        (vec![], vec![], vec![], vec![], vec![], vec![], vec![]);
    let mut acc = (M3::identity(), V3::zeros());
    let mut chain_joint_body: HashMap<usize, usize> = HashMap::new();
    for &ji in path {
        let j = &robot.joints[ji];
        let origin = pose(&j.origin);
        match j.joint_type {
            urdf_rs::JointType::Fixed => acc = compose(&acc, &origin),
            urdf_rs::JointType::Revolute
            | urdf_rs::JointType::Continuous
            | urdf_rs::JointType::Prismatic => {
                let raw = V3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]);
                let nrm = raw.norm();
                if !(nrm.is_finite() && nrm > 1e-12) {
                    return Err(DynamicsError::InvalidAxis {
                        joint: j.name.clone(),
                        axis: j.axis.xyz.0,
                    });
                }
                let axis = raw / nrm;
                let (r, p) = compose(&acc, &origin);
                acc = (M3::identity(), V3::zeros());
                let kind = match j.joint_type {
                    urdf_rs::JointType::Revolute => JointKind::Revolute,
                    urdf_rs::JointType::Continuous => JointKind::Continuous,
                    _ => JointKind::Prismatic,
                };
                chain_joint_body.insert(ji, bodies.len());
                bodies.push(Body {
                    kind,
                    axis,
                    axis_kind: axis_kind(&axis),
                    rot: r,
                    pos: p,
                    plane_axis: Body::plane_axis_of(kind, &r, axis_kind(&axis)),
                });
                joint_names.push(j.name.clone());
                link_names.push(j.child.link.clone());
                kinds.push(kind);
                if kind == JointKind::Continuous {
                    lower.push(f64::NEG_INFINITY);
                    upper.push(f64::INFINITY);
                } else {
                    lower.push(j.limit.lower);
                    upper.push(j.limit.upper);
                }
                vel.push(j.limit.velocity);
                eff.push(j.limit.effort);
                let (d, f) = j
                    .dynamics
                    .as_ref()
                    .map(|d| (d.damping, d.friction))
                    .unwrap_or((0.0, 0.0));
                for (what, v) in [("damping", d), ("friction", f)] {
                    if !v.is_finite() || v < 0.0 {
                        return Err(DynamicsError::InvalidValue {
                            what: format!("<dynamics {what}> of joint `{}`", j.name),
                            value: v,
                        });
                    }
                }
                visc.push(d);
                coul.push(f);
                arm.push(extras.armature.get(&j.name).copied().unwrap_or(0.0));
            }
            _ => {
                return Err(DynamicsError::UnsupportedJoint {
                    joint: j.name.clone(),
                    kind: type_name(&j.joint_type).into(),
                });
            }
        }
    }
    Ok(Chain {
        bodies,
        joint_names,
        link_names,
        kinds,
        lower,
        upper,
        vel,
        eff,
        visc,
        coul,
        arm,
        chain_joint_body,
        tool: acc,
    })
}

/// Validates every inertial in the file.
fn check_inertials(robot: &urdf_rs::Robot, extras: &Extras) -> Result<(), DynamicsError> {
    for l in &robot.links {
        let m = l.inertial.mass.value;
        if !m.is_finite() || m < 0.0 {
            return Err(DynamicsError::InvalidMass {
                link: l.name.clone(),
                mass: m,
            });
        }
        if extras.has_inertial.contains(&l.name) {
            check_inertia(&l.name, &inertia_matrix(&l.inertial.inertia), m > 0.0)?;
        }
    }

    Ok(())
}

/// The inertia of each body of the chain.
fn lump_inertias(
    robot: &urdf_rs::Robot,
    tree: &LinkTree,
    base: usize,
    chain: &Chain,
    extras: &Extras,
) -> Result<Vec<SpatialInertia>, DynamicsError> {
    let nv = chain.bodies.len();
    let child_of = |j: usize| tree.link_index[robot.joints[j].child.link.as_str()];
    // Lump every link below base into the body it is rigidly attached to (off-chain movable joints are
    // locked at q = 0); links attached to the base before the first actuated joint belong to the ground.
    let mut inertias = vec![SpatialInertia::ZERO; nv];
    let mut has_inertial = vec![false; nv];
    // (link, owner body, pose of link in owner frame)
    let mut stack: Vec<(usize, Option<usize>, (M3, V3))> =
        vec![(base, None, (M3::identity(), V3::zeros()))];
    while let Some((l, owner, t)) = stack.pop() {
        let link = &robot.links[l];
        if let Some(b) = owner
            && extras.has_inertial.contains(&link.name)
        {
            has_inertial[b] = true;
            let (ri, pi) = pose(&link.inertial.origin);
            let ic = ri * inertia_matrix(&link.inertial.inertia) * ri.transpose();
            let si = SpatialInertia::from_com(link.inertial.mass.value, &pi, &ic)
                .transformed(&t.0, &t.1);
            inertias[b] = inertias[b].add(&si);
        }
        for &ji in &tree.child_joints[l] {
            let c = child_of(ji);
            match chain.chain_joint_body.get(&ji) {
                Some(&b) => stack.push((c, Some(b), (M3::identity(), V3::zeros()))),
                None => stack.push((c, owner, compose(&t, &pose(&robot.joints[ji].origin)))),
            }
        }
    }
    if let Some(b) = (0..nv).find(|&b| !has_inertial[b]) {
        return Err(DynamicsError::MissingInertia {
            joint: chain.joint_names[b].clone(),
            link: chain.link_names[b].clone(),
        });
    }
    Ok(inertias)
}

fn inertia_matrix(i: &urdf_rs::Inertia) -> M3 {
    M3::new(
        i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
    )
}

/// Default tip: the leaves below base that are reached through at least one movable joint. If they all
/// pass through the same actuated joints (they differ only by fixed frames after the last one), the tip is
/// the candidate named `tool0` (ROS-Industrial convention) if there is one, else their deepest common
/// link. Otherwise the choice is ambiguous and an error lists the candidates.
fn default_tip(
    robot: &urdf_rs::Robot,
    base: usize,
    child_joints: &[Vec<usize>],
    child_of: &dyn Fn(usize) -> usize,
    path_to: &dyn Fn(usize) -> Option<Vec<usize>>,
) -> Result<usize, DynamicsError> {
    let mut leaves = Vec::new();
    let mut stack = vec![base];
    while let Some(l) = stack.pop() {
        if child_joints[l].is_empty() {
            leaves.push(l);
        }
        for &j in &child_joints[l] {
            stack.push(child_of(j));
        }
    }
    let mut cands: Vec<(usize, Vec<usize>, Vec<usize>)> = Vec::new(); // (leaf, path, actuated joints)
    for &l in &leaves {
        let p = path_to(l).expect("leaf below base");
        let act: Vec<usize> = p
            .iter()
            .copied()
            .filter(|&j| is_movable(&robot.joints[j].joint_type))
            .collect();
        if !act.is_empty() {
            cands.push((l, p, act));
        }
    }
    cands.sort_by(|a, b| robot.links[a.0].name.cmp(&robot.links[b.0].name));
    let base_name = robot.links[base].name.clone();
    if cands.is_empty() {
        return Err(DynamicsError::NoActuatedJoints {
            base: base_name.clone(),
            tip: base_name,
        });
    }
    if cands.iter().any(|c| c.2 != cands[0].2) {
        return Err(DynamicsError::AmbiguousTip {
            base: base_name,
            candidates: cands
                .iter()
                .map(|c| robot.links[c.0].name.clone())
                .collect(),
        });
    }
    if cands.len() == 1 {
        return Ok(cands[0].0);
    }
    if let Some(c) = cands.iter().find(|c| robot.links[c.0].name == "tool0") {
        return Ok(c.0);
    }
    // deepest common prefix of the joint paths
    let mut k = 0;
    while cands
        .iter()
        .all(|c| c.1.len() > k && c.1[k] == cands[0].1[k])
    {
        k += 1;
    }
    Ok(child_of(cands[0].1[k - 1]))
}
