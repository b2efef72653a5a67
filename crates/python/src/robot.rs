//! `tomp.Robot`: a `tomp_dynamics::Model` with its `Data` workspace.

use crate::arrays::{self, any_array, rows, shaped, vec1};
use crate::errors::{dyn_err, guard, ik_err};
use crate::payload::Payload;
use nalgebra::{Isometry3, Matrix3, Matrix4, Rotation3, Translation3, UnitQuaternion};
use numpy::{PyArray1, PyArrayDyn};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use tomp_dynamics::ik::{
    Configuration, DlsSettings, DlsStatus, Elbow, OpwParameters, Shoulder, UrParameters, Wrist,
    ik_dls, opw_inverse_with, ur_inverse,
};
use tomp_dynamics::{ChainSpec, Data, Friction, Model};

/// A serial-chain robot from URDF: limits, payload, friction and the rigid-body algorithms
/// (Pinocchio's names): `rnea`, `crba`, `aba`, `gravity`, `forward_kinematics`, `jacobian`, `ik`.
///
/// Vectors are 1-D float64 arrays of length `nv` (rad, rad/s, rad/s², N·m); every algorithm also
/// takes a batch, a 2-D array of shape (K, nv), and returns a batch. A Robot owns a workspace, so
/// one Robot is used by one thread at a time (use `copy()` for another thread).
#[pyclass(module = "tomp")]
pub struct Robot {
    model: Model,
    data: Data,
    /// OPW parameters, extracted on the first `ik` call (or the reason the arm is not OPW).
    opw: Option<Result<OpwParameters, String>>,
    /// UR parameters, extracted on the first `ik(kind="ur")` call (or why the arm is not UR).
    ur: Option<Result<UrParameters, String>>,
}

impl Robot {
    /// A robot over `model` with a fresh workspace.
    pub fn from_model(model: Model) -> Robot {
        let data = Data::new(&model);
        Robot {
            model,
            data,
            opw: None,
            ur: None,
        }
    }

    /// The model (with the current payload and friction).
    pub fn model(&self) -> &Model {
        &self.model
    }

    fn spec(tip: Option<String>, base: Option<String>) -> ChainSpec {
        ChainSpec { base, tip }
    }

    /// Runs `f` on every row of the (K, nv) batches `ins`, writing `out_len` values per row.
    fn per_row<'py>(
        &mut self,
        py: Python<'py>,
        ins: &[(&Bound<'py, PyAny>, &str)],
        out_shape: &[usize],
        mut f: impl FnMut(&Model, &mut Data, &[&[f64]], &mut Vec<f64>),
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let nv = self.model.nv;
        let mut parsed = Vec::with_capacity(ins.len());
        let mut k0: Option<(usize, bool)> = None;
        for (obj, what) in ins {
            let (v, k, batched) = rows(obj, what, nv)?;
            match k0 {
                None => k0 = Some((k, batched)),
                Some((k1, b1)) if k1 != k || b1 != batched => {
                    return Err(PyValueError::new_err(format!(
                        "{what} has {k} rows, the first argument {k1} (give all as ({nv},) or all as (K, {nv}))"
                    )));
                }
                _ => {}
            }
            parsed.push(v);
        }
        let (k, batched) = k0.unwrap_or((1, false));
        let per: usize = out_shape.iter().product();
        let mut out = Vec::with_capacity(k * per);
        guard(|| {
            let mut row: Vec<&[f64]> = Vec::with_capacity(parsed.len());
            for i in 0..k {
                row.clear();
                row.extend(parsed.iter().map(|v| &v[i * nv..(i + 1) * nv]));
                f(&self.model, &mut self.data, &row, &mut out);
            }
            Ok(())
        })?;
        let mut shape = Vec::with_capacity(out_shape.len() + 1);
        if batched {
            shape.push(k);
        }
        shape.extend_from_slice(out_shape);
        Ok(shaped(py, out, &shape))
    }

    fn opw(&mut self) -> PyResult<&OpwParameters> {
        if self.opw.is_none() {
            let r =
                guard(|| Ok(OpwParameters::from_model(&self.model).map_err(|e| e.to_string())))?;
            self.opw = Some(r);
        }
        match self.opw.as_ref().expect("set above") {
            Ok(p) => Ok(p),
            Err(m) => Err(PyValueError::new_err(m.clone())),
        }
    }
}

impl Robot {
    fn ur(&mut self) -> PyResult<&UrParameters> {
        if self.ur.is_none() {
            let r = guard(|| Ok(UrParameters::from_model(&self.model).map_err(|e| e.to_string())))?;
            self.ur = Some(r);
        }
        match self.ur.as_ref().expect("set above") {
            Ok(p) => Ok(p),
            Err(m) => Err(PyValueError::new_err(m.clone())),
        }
    }
}

impl Robot {
    /// `ik(kind="numeric")`: damped least squares from `seed`, `hold` joints fixed.
    fn ik_numeric<'py>(
        &mut self,
        py: Python<'py>,
        pose: &Isometry3<f64>,
        seed: &Bound<'py, PyAny>,
        hold: &[String],
        position_tolerance: f64,
    ) -> PyResult<Option<Bound<'py, PyArray1<f64>>>> {
        let nv = self.model.nv;
        let seed = arrays::vector(seed, "seed", Some(nv))?;
        if !(position_tolerance.is_finite() && position_tolerance > 0.0) {
            return Err(PyValueError::new_err(format!(
                "position_tolerance = {position_tolerance} must be finite and > 0"
            )));
        }
        let mut locked = Vec::with_capacity(hold.len());
        for name in hold {
            let j = self
                .model
                .joint_names
                .iter()
                .position(|x| x == name)
                .ok_or_else(|| {
                    PyValueError::new_err(format!(
                        "hold names `{name}`, not a joint of the chain ({})",
                        self.model.joint_names.join(", ")
                    ))
                })?;
            locked.push(j);
        }
        // The settings of the pipeline's numeric solver (crates/active, PoseSolver::new).
        let settings = DlsSettings {
            locked_joints: locked,
            position_tolerance: position_tolerance.min(1e-10),
            ..DlsSettings::default()
        };
        let (model, data) = (&self.model, &mut self.data);
        let q = guard(|| {
            let sol = ik_dls(model, data, pose, &seed, &settings).map_err(ik_err)?;
            let r = sol.report;
            let ok = r.status == DlsStatus::Converged
                || (r.position_error <= position_tolerance
                    && r.orientation_error <= position_tolerance);
            Ok(ok.then_some(sol.q))
        })?;
        Ok(q.map(|q| vec1(py, &q)))
    }
}

/// The inverse-kinematics solver of `Robot.ik` (a scenario's `[robot] ik`).
#[derive(Clone, Copy, PartialEq, Eq)]
enum IkKind {
    Opw,
    Ur,
    Numeric,
}

fn ik_kind(kind: &str) -> PyResult<IkKind> {
    match kind.to_ascii_lowercase().as_str() {
        "opw" => Ok(IkKind::Opw),
        "ur" => Ok(IkKind::Ur),
        "numeric" => Ok(IkKind::Numeric),
        _ => Err(PyValueError::new_err(format!(
            "kind {kind:?}: expected \"opw\", \"ur\" or \"numeric\" (a scenario's [robot] ik)"
        ))),
    }
}

fn push_iso(out: &mut Vec<f64>, iso: &Isometry3<f64>) {
    let m: Matrix4<f64> = iso.to_homogeneous();
    for r in 0..4 {
        for c in 0..4 {
            out.push(m[(r, c)]);
        }
    }
}

/// A 4x4 homogeneous transform (rotation part orthonormal within 1e-6) as an isometry.
pub fn pose_of(obj: &Bound<'_, PyAny>) -> PyResult<Isometry3<f64>> {
    let (shape, v) = any_array(obj, "pose")?;
    if shape != [4, 4] {
        return Err(PyValueError::new_err(format!(
            "pose must be a 4x4 homogeneous transform, got shape {shape:?}"
        )));
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "pose[{}, {}] is not finite",
            i / 4,
            i % 4
        )));
    }
    let r = Matrix3::new(v[0], v[1], v[2], v[4], v[5], v[6], v[8], v[9], v[10]);
    let off = (r.transpose() * r - Matrix3::identity()).abs().max();
    if off > 1e-6 || (r.determinant() - 1.0).abs() > 1e-6 {
        return Err(PyValueError::new_err(format!(
            "pose: the rotation part is not a rotation (|R^T R - I| = {off:.1e}, det = {:.6})",
            r.determinant()
        )));
    }
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    Ok(Isometry3::from_parts(
        Translation3::new(v[3], v[7], v[11]),
        q,
    ))
}

/// "front-up-noflip", "back,down,flip", ... or an index 0..8 as an OPW configuration.
pub fn configuration_of(obj: &Bound<'_, PyAny>) -> PyResult<Configuration> {
    if let Ok(i) = obj.extract::<usize>() {
        return Configuration::ALL
            .get(i)
            .copied()
            .ok_or_else(|| PyValueError::new_err(format!("configuration index {i} not in 0..8")));
    }
    let s: String = obj.extract().map_err(|_| {
        pyo3::exceptions::PyTypeError::new_err(
            "configuration must be a string like \"front-up-noflip\" or an index 0..8",
        )
    })?;
    let words: Vec<String> = s
        .split(|c: char| !c.is_ascii_alphanumeric() && c != '_')
        .filter(|w| !w.is_empty())
        .map(|w| w.to_ascii_lowercase())
        .collect();
    let bad = || {
        PyValueError::new_err(format!(
            "configuration {s:?}: expected three words shoulder-elbow-wrist, e.g. \"front-up-noflip\" (shoulder front|back, elbow up|down, wrist noflip|flip)"
        ))
    };
    if words.len() != 3 {
        return Err(bad());
    }
    let shoulder = match words[0].as_str() {
        "front" => Shoulder::Front,
        "back" => Shoulder::Back,
        _ => return Err(bad()),
    };
    let elbow = match words[1].as_str() {
        "up" => Elbow::Up,
        "down" => Elbow::Down,
        _ => return Err(bad()),
    };
    let wrist = match words[2].as_str() {
        "noflip" | "no_flip" => Wrist::NoFlip,
        "flip" => Wrist::Flip,
        _ => return Err(bad()),
    };
    Ok(Configuration {
        shoulder,
        elbow,
        wrist,
    })
}

fn friction_name(f: &Friction) -> String {
    match f {
        Friction::Off => "off".into(),
        Friction::Exact => "exact".into(),
        Friction::Smooth { velocity_scale } => format!("smooth({velocity_scale})"),
    }
}

#[pymethods]
impl Robot {
    /// Robot.from_urdf(path, tip=None, base=None): loads a URDF file; the chain runs from `base`
    /// (default: the root link) to `tip` (default: the unique leaf, `tool0` if present). Raises
    /// FileNotFoundError / OSError if the file cannot be read, ValueError for invalid URDF.
    #[staticmethod]
    #[pyo3(signature = (path, tip = None, base = None))]
    fn from_urdf(
        path: std::path::PathBuf,
        tip: Option<String>,
        base: Option<String>,
    ) -> PyResult<Robot> {
        guard(|| {
            Model::from_urdf_file_with(&path, &Self::spec(tip, base))
                .map(Robot::from_model)
                .map_err(dyn_err)
        })
    }

    /// Robot.from_urdf_string(xml, tip=None, base=None): the same from URDF text.
    #[staticmethod]
    #[pyo3(signature = (xml, tip = None, base = None))]
    fn from_urdf_string(xml: &str, tip: Option<String>, base: Option<String>) -> PyResult<Robot> {
        guard(|| {
            Model::from_urdf_str_with(xml, &Self::spec(tip, base))
                .map(Robot::from_model)
                .map_err(dyn_err)
        })
    }

    /// An independent copy (model, payload, friction; a new workspace).
    fn copy(&self) -> Robot {
        Robot::from_model(self.model.clone())
    }

    fn __copy__(&self) -> Robot {
        self.copy()
    }

    fn __repr__(&self) -> String {
        format!(
            "Robot(name={:?}, nv={}, base={:?}, tip={:?}, payload_mass={})",
            self.model.name,
            self.model.nv,
            self.model.base_link,
            self.model.tip_link,
            self.model.payload().mass
        )
    }

    /// Robot name from the URDF.
    #[getter]
    fn name(&self) -> String {
        self.model.name.clone()
    }

    /// Number of velocity degrees of freedom (joints on the chain).
    #[getter]
    fn nv(&self) -> usize {
        self.model.nv
    }

    /// Number of configuration variables (equal to `nv` for revolute and prismatic joints).
    #[getter]
    fn nq(&self) -> usize {
        self.model.nq
    }

    /// Joint names along the chain.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model.joint_names.clone()
    }

    /// Base link of the chain.
    #[getter]
    fn base_link(&self) -> String {
        self.model.base_link.clone()
    }

    /// Tip link of the chain (the payload frame).
    #[getter]
    fn tip_link(&self) -> String {
        self.model.tip_link.clone()
    }

    /// Lower position limits (rad or m), shape (nv,).
    #[getter]
    fn lower<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, &self.model.lower)
    }

    /// Upper position limits (rad or m), shape (nv,).
    #[getter]
    fn upper<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, &self.model.upper)
    }

    /// Velocity limits (rad/s), shape (nv,).
    #[getter]
    fn velocity_limit<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, &self.model.velocity_limit)
    }

    /// Torque limits (N·m), shape (nv,).
    #[getter]
    fn effort_limit<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, &self.model.effort_limit)
    }

    /// All limits as a dict of (nv,) arrays: lower, upper (rad), velocity (rad/s), effort (N·m).
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("lower", self.lower(py))?;
        d.set_item("upper", self.upper(py))?;
        d.set_item("velocity", self.velocity_limit(py))?;
        d.set_item("effort", self.effort_limit(py))?;
        Ok(d)
    }

    /// Viscous friction coefficients (N·m·s/rad), shape (nv,).
    #[getter]
    fn viscous<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, &self.model.viscous)
    }

    /// Coulomb friction torques (N·m), shape (nv,).
    #[getter]
    fn coulomb<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, &self.model.coulomb)
    }

    /// Rotor armature (reflected inertia, kg·m²), shape (nv,).
    #[getter]
    fn armature<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, &self.model.armature)
    }

    /// Total mass of the links (kg), payload excluded.
    #[getter]
    fn total_mass(&self) -> f64 {
        self.model.total_mass()
    }

    /// Friction model: "off", "exact" (viscous + Coulomb with sign(qd); the default) or
    /// "smooth(v)" (Coulomb smoothed by tanh(qd / v)).
    #[getter]
    fn friction(&self) -> String {
        friction_name(&self.model.friction)
    }

    /// set_friction(kind, velocity_scale=0.05): kind "off", "exact" or "smooth" (tanh with
    /// `velocity_scale` rad/s). Raises ValueError for an unknown kind or a non-positive scale.
    #[pyo3(signature = (kind, velocity_scale = 0.05))]
    fn set_friction(&mut self, kind: &str, velocity_scale: f64) -> PyResult<()> {
        let f = match kind {
            "off" => Friction::Off,
            "exact" => Friction::Exact,
            "smooth" => Friction::Smooth { velocity_scale },
            _ => {
                return Err(PyValueError::new_err(format!(
                    "friction {kind:?}: expected \"off\", \"exact\" or \"smooth\""
                )));
            }
        };
        guard(|| self.model.set_friction(f).map_err(dyn_err))?;
        self.data = Data::new(&self.model);
        Ok(())
    }

    /// set_payload(mass, com=None, inertia=None): attaches a payload to the tip link (mass kg,
    /// centre of mass m in the tip frame, inertia kg·m² about the centre of mass; see Payload).
    /// `mass` may also be a tomp.Payload. Raises ValueError for an invalid payload.
    #[pyo3(signature = (mass, com = None, inertia = None))]
    fn set_payload(
        &mut self,
        mass: &Bound<'_, PyAny>,
        com: Option<&Bound<'_, PyAny>>,
        inertia: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let p = if let Ok(p) = mass.cast::<Payload>() {
            if com.is_some() || inertia.is_some() {
                return Err(PyValueError::new_err(
                    "set_payload: give a Payload alone or mass, com, inertia",
                ));
            }
            p.get().clone()
        } else {
            Payload::build(mass.extract()?, com, inertia)?
        };
        guard(|| self.model.set_payload(&p.to_rust()).map_err(dyn_err))
    }

    /// The current payload (a tomp.Payload).
    #[getter]
    fn payload(&self) -> Payload {
        let p = self.model.payload();
        let mut inertia = [0.0; 9];
        for r in 0..3 {
            for c in 0..3 {
                inertia[3 * r + c] = p.inertia[(r, c)];
            }
        }
        Payload {
            mass: p.mass,
            com: [p.com.x, p.com.y, p.com.z],
            inertia,
        }
    }

    /// rnea(q, qd, qdd) -> tau: inverse dynamics (recursive Newton-Euler), payload, armature and
    /// friction included. (nv,) arrays, or (K, nv) batches -> (K, nv).
    fn rnea<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let nv = self.model.nv;
        self.per_row(
            py,
            &[(q, "q"), (qd, "qd"), (qdd, "qdd")],
            &[nv],
            |m, d, r, out| out.extend_from_slice(tomp_dynamics::rnea(m, d, r[0], r[1], r[2])),
        )
    }

    /// gravity(q) -> g(q) = rnea(q, 0, 0) (N·m); (nv,) or (K, nv).
    fn gravity<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let nv = self.model.nv;
        self.per_row(py, &[(q, "q")], &[nv], |m, d, r, out| {
            out.extend_from_slice(tomp_dynamics::gravity(m, d, r[0]))
        })
    }

    /// crba(q) -> M(q): joint-space inertia matrix (composite rigid-body algorithm, armature on
    /// the diagonal), (nv, nv); a (K, nv) batch gives (K, nv, nv).
    fn crba<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let nv = self.model.nv;
        self.per_row(py, &[(q, "q")], &[nv, nv], |m, d, r, out| {
            let mm = tomp_dynamics::crba(m, d, r[0]);
            for i in 0..nv {
                for j in 0..nv {
                    out.push(mm[(i, j)]);
                }
            }
        })
    }

    /// aba(q, qd, tau) -> qdd: forward dynamics (articulated-body algorithm), consistent with
    /// rnea: rnea(q, qd, aba(q, qd, tau)) == tau. (nv,) or (K, nv).
    fn aba<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let nv = self.model.nv;
        self.per_row(
            py,
            &[(q, "q"), (qd, "qd"), (tau, "tau")],
            &[nv],
            |m, d, r, out| out.extend_from_slice(tomp_dynamics::aba(m, d, r[0], r[1], r[2])),
        )
    }

    /// forward_kinematics(q) -> the tool (tip-link) pose in the base frame as a 4x4 homogeneous
    /// transform; a (K, nv) batch gives (K, 4, 4).
    fn forward_kinematics<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        self.per_row(py, &[(q, "q")], &[4, 4], |m, d, r, out| {
            push_iso(out, &tomp_dynamics::tool_pose(m, d, r[0]))
        })
    }

    /// jacobian(q) -> J (6, nv): geometric Jacobian of the tool-frame origin, rows
    /// [linear; angular] in world axes; a (K, nv) batch gives (K, 6, nv).
    fn jacobian<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let nv = self.model.nv;
        self.per_row(py, &[(q, "q")], &[6, nv], |m, d, r, out| {
            let j = tomp_dynamics::jacobian(m, d, r[0]);
            for i in 0..6 {
                for c in 0..nv {
                    out.push(j[(i, c)]);
                }
            }
        })
    }

    /// ik(pose, configuration="front-up-noflip", reference=None, *, kind="opw", seed=None,
    /// hold=(), position_tolerance=1e-9) -> q or None: inverse kinematics of a 4x4 tool pose in
    /// the base frame with the solver a scenario's `[robot] ik` names.
    ///
    /// kind "opw" (analytic, ortho-parallel 6R arms with a spherical wrist: ABB, KUKA, Fanuc,
    /// Stäubli) and "ur" (analytic, Universal-Robots-shaped 6R arms: axes 2-4 parallel, offset
    /// wrist): the solution in the arm configuration `configuration` ("shoulder-elbow-wrist":
    /// front|back, up|down, noflip|flip, or an index 0..8; default "front-up-noflip"). Joints with
    /// a range wider than one turn: with `reference` (a (6,) configuration, e.g. the current one)
    /// the representation within limits nearest to it, otherwise the one nearest to the middle of
    /// each range. None if the pose is out of reach in that configuration or outside the joint
    /// limits. ValueError if the arm does not have the solver's geometry.
    ///
    /// kind "numeric" (damped least squares, any chain; what the pipeline runs for
    /// `ik = "numeric"`): starts from `seed` (required, (nv,) rad), which picks the branch (no
    /// `configuration` or `reference`); keeps every iterate within the joint limits; the joints
    /// named in `hold` (URDF joint names, e.g. the redundancy joint of a 7-joint arm) stay at their
    /// seed value. The result is returned when the solver converged or both the position error
    /// (m) and the orientation error (rad) are at most `position_tolerance`, as for a scenario's
    /// `[robot.numeric]`; None otherwise.
    ///
    /// Raises ValueError for a pose that is not a rigid transform or bad arguments.
    #[pyo3(signature = (
        pose,
        configuration = None,
        reference = None,
        *,
        kind = "opw",
        seed = None,
        hold = Vec::new(),
        position_tolerance = 1e-9
    ))]
    #[allow(clippy::too_many_arguments)]
    fn ik<'py>(
        &mut self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        configuration: Option<&Bound<'py, PyAny>>,
        reference: Option<&Bound<'py, PyAny>>,
        kind: &str,
        seed: Option<&Bound<'py, PyAny>>,
        hold: Vec<String>,
        position_tolerance: f64,
    ) -> PyResult<Option<Bound<'py, PyArray1<f64>>>> {
        let kind = ik_kind(kind)?;
        let iso = pose_of(pose)?;
        let configuration = configuration.filter(|c| !c.is_none());
        let reference = reference.filter(|r| !r.is_none());
        let seed = seed.filter(|s| !s.is_none());
        if kind == IkKind::Numeric {
            if configuration.is_some() || reference.is_some() {
                return Err(PyValueError::new_err(
                    "kind=\"numeric\" takes no configuration or reference: the seed picks the branch",
                ));
            }
            let seed = seed.ok_or_else(|| {
                PyValueError::new_err("kind=\"numeric\" needs seed=, a (nv,) joint vector")
            })?;
            return self.ik_numeric(py, &iso, seed, &hold, position_tolerance);
        }
        if seed.is_some() || !hold.is_empty() {
            return Err(PyValueError::new_err(
                "seed and hold are for kind=\"numeric\"; the analytic solvers take configuration and reference",
            ));
        }
        let config = match configuration {
            Some(c) => configuration_of(c)?,
            None => Configuration::ALL[0],
        };
        let reference = match reference {
            Some(r) => {
                let v = arrays::vector(r, "reference", Some(6))?;
                Some([v[0], v[1], v[2], v[3], v[4], v[5]])
            }
            None => None,
        };
        let q = if kind == IkKind::Opw {
            let params = self.opw()?.clone();
            guard(|| {
                let sol = opw_inverse_with(&params, &iso, config).map_err(ik_err)?;
                Ok(sol.and_then(|s| match reference {
                    Some(r) => params.closest_equivalent(&s.q, &r),
                    None => s.within_limits.then_some(s.q),
                }))
            })?
        } else {
            let params = self.ur()?.clone();
            guard(|| {
                // All branches, then the one asked for (as the pipeline's pools do): a pose near a
                // singularity still has a solution, where `ur_inverse_with` refuses it.
                let sol = ur_inverse(&params, &iso)
                    .map_err(ik_err)?
                    .get(config)
                    .copied();
                Ok(sol.and_then(|s| match reference {
                    Some(r) => params.closest_equivalent(&s.q, &r),
                    None => s.within_limits.then_some(s.q),
                }))
            })?
        };
        Ok(q.map(|q| vec1(py, &q)))
    }
}
