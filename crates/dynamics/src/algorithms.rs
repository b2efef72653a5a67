//! RNEA, CRBA, ABA, RNEA derivatives and energies. See the crate docs for the equations.
#![allow(clippy::needless_range_loop)] // index loops mirror the recursions' notation

use nalgebra::{DMatrix, Matrix3, Matrix6, Vector6};

use crate::data::WorldBody;
use crate::kinematics::{joint_transform, world_placements};
use crate::model::JointKind;
use crate::spatial::{M3, V3, cross_f, cross_m, skew};
use crate::{Data, Model};

#[inline(always)]
fn check(model: &Model, name: &str, x: &[f64]) {
    assert_eq!(
        x.len(),
        model.nv,
        "{name} must have length nv = {}",
        model.nv
    );
}

/// Body-frame RNEA core: writes `τ` (without armature and friction) into `out`.
#[inline(always)]
fn rnea_core(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: Option<&[f64]>,
    qdd: Option<&[f64]>,
    tau: &mut [f64],
) {
    let n = model.nv;
    let mut w = V3::zeros();
    let mut v = V3::zeros();
    let mut dw = V3::zeros();
    let mut dv = -model.gravity;
    for i in 0..n {
        let b = &model.bodies[i];
        let (r, p) = joint_transform(b, q[i]);
        let rt = r.transpose();
        let qdi = qd.map_or(0.0, |x| x[i]);
        let qddi = qdd.map_or(0.0, |x| x[i]);
        let aq = b.axis * qdi;
        let mut wi = rt * w;
        let mut vi = rt * (v + w.cross(&p));
        let mut dwi = rt * dw;
        let mut dvi = rt * (dv + dw.cross(&p));
        match b.kind {
            JointKind::Prismatic => {
                vi += aq;
                dvi += b.axis * qddi + wi.cross(&aq);
            }
            _ => {
                wi += aq;
                dwi += b.axis * qddi + wi.cross(&aq);
                dvi += vi.cross(&aq);
            }
        }
        let inertia = &model.inertias[i];
        let (kn, kf) = inertia.mul(&wi, &vi);
        let (an, af) = inertia.mul(&dwi, &dvi);
        data.f_n[i] = an + wi.cross(&kn) + vi.cross(&kf);
        data.f_f[i] = af + wi.cross(&kf);
        data.loc_r[i] = r;
        data.loc_p[i] = p;
        w = wi;
        v = vi;
        dw = dwi;
        dv = dvi;
    }
    for i in (0..n).rev() {
        let b = &model.bodies[i];
        let (fni, ffi) = (data.f_n[i], data.f_f[i]);
        tau[i] = match b.kind {
            JointKind::Prismatic => b.axis.dot(&ffi),
            _ => b.axis.dot(&fni),
        };
        if i > 0 {
            let r = &data.loc_r[i];
            let rf = r * ffi;
            data.f_f[i - 1] += rf;
            data.f_n[i - 1] += r * fni + data.loc_p[i].cross(&rf);
        }
    }
}

/// Inverse dynamics (recursive Newton–Euler):
/// `τ = M(q) q̈ + C(q, q̇) q̇ + g(q) + diag(armature) q̈ + τ_f(q̇)`, payload included. Result in `data.tau`.
pub fn rnea<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> &'a [f64] {
    check(model, "q", q);
    check(model, "qd", qd);
    check(model, "qdd", qdd);
    let mut tau = std::mem::take(&mut data.tau);
    rnea_core(model, data, q, Some(qd), Some(qdd), &mut tau);
    for j in 0..model.nv {
        tau[j] += model.armature[j] * qdd[j] + model.friction_j(j, qd[j]);
    }
    data.tau = tau;
    &data.tau
}

/// Gravity torques `g(q) = rnea(q, 0, 0)`. Result in `data.g`.
pub fn gravity<'a>(model: &Model, data: &'a mut Data, q: &[f64]) -> &'a [f64] {
    check(model, "q", q);
    let mut g = std::mem::take(&mut data.g);
    rnea_core(model, data, q, None, None, &mut g);
    data.g = g;
    &data.g
}

/// Nonlinear effects `C(q, q̇) q̇ + g(q) + τ_f(q̇) = rnea(q, q̇, 0)` (friction included so that
/// `M q̈ + nle = τ`). Result in `data.nle`.
pub fn nonlinear_effects<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &[f64],
    qd: &[f64],
) -> &'a [f64] {
    check(model, "q", q);
    check(model, "qd", qd);
    let mut h = std::mem::take(&mut data.nle);
    rnea_core(model, data, q, Some(qd), None, &mut h);
    for j in 0..model.nv {
        h[j] += model.friction_j(j, qd[j]);
    }
    data.nle = h;
    &data.nle
}

/// World-frame motion subspace of joint `i` (after `world_placements`).
#[inline(always)]
fn subspace(model: &Model, data: &Data, i: usize) -> (V3, V3) {
    let z = data.wr[i] * model.bodies[i].axis;
    match model.bodies[i].kind {
        JointKind::Prismatic => (V3::zeros(), z),
        _ => (z, data.wp[i].cross(&z)),
    }
}

/// World-frame body inertias and motion subspaces.
#[inline(always)]
fn world_inertias(model: &Model, data: &mut Data) {
    for i in 0..model.nv {
        let (sw, sv) = subspace(model, data, i);
        let wb = &mut data.world[i];
        wb.s_w = sw;
        wb.s_v = sv;
        wb.inertia = model.inertias[i].transformed(&data.wr[i], &data.wp[i]);
    }
}

#[inline(always)]
fn dot6(aw: &V3, av: &V3, bw: &V3, bv: &V3) -> f64 {
    aw.dot(bw) + av.dot(bv)
}

/// Joint-space inertia matrix (composite rigid-body algorithm), armature added on the diagonal:
/// `M_{jk} = S_jᵀ I^c_{max(j,k)} S_k + δ_{jk} armature_j`. Result in `data.mass_matrix` (full symmetric).
pub fn crba<'a>(model: &Model, data: &'a mut Data, q: &[f64]) -> &'a DMatrix<f64> {
    world_placements(model, data, q);
    world_inertias(model, data);
    let n = model.nv;
    for i in (0..n).rev() {
        let (fw, fv) = composite_force(model, data, i);
        for k in 0..=i {
            let wk = &data.world[k];
            let m = dot6(&fw, &fv, &wk.s_w, &wk.s_v);
            data.mass_matrix[(i, k)] = m;
            data.mass_matrix[(k, i)] = m;
        }
        data.mass_matrix[(i, i)] += model.armature[i];
    }
    &data.mass_matrix
}

/// The diagonal of [`crba`]'s joint-space inertia matrix into `diag` (`nv` values): the same
/// composite inertias and products for `k = j`, bit for bit, without the off-diagonal ones (a
/// linearised torque correction needs only `M_jj`).
///
/// # Panics
/// If `diag` is not `nv` long.
pub fn mass_matrix_diagonal(model: &Model, data: &mut Data, q: &[f64], diag: &mut [f64]) {
    assert_eq!(diag.len(), model.nv, "diag must have length nv");
    world_placements(model, data, q);
    world_inertias(model, data);
    for i in (0..model.nv).rev() {
        let (fw, fv) = composite_force(model, data, i);
        let wi = &data.world[i];
        diag[i] = dot6(&fw, &fv, &wi.s_w, &wi.s_v) + model.armature[i];
    }
}

/// CRBA's step for body `i` (after `i + 1`'s): its composite inertia `I^c_i` (world frame) into
/// `data.world[i].composite`, and the force `I^c_i S_i` of its joint's motion.
#[inline(always)]
fn composite_force(model: &Model, data: &mut Data, i: usize) -> (V3, V3) {
    let c = if i + 1 < model.nv {
        data.world[i].inertia.add(&data.world[i + 1].composite)
    } else {
        data.world[i].inertia
    };
    data.world[i].composite = c;
    let wi = &data.world[i];
    c.mul(&wi.s_w, &wi.s_v)
}

fn inertia6(i: &crate::spatial::SpatialInertia) -> Matrix6<f64> {
    let mut m = Matrix6::zeros();
    let h = skew(&i.h);
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&i.i_o);
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(&h);
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(&h.transpose());
    m.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&(Matrix3::identity() * i.m));
    m
}

fn v6(a: &V3, b: &V3) -> Vector6<f64> {
    Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z)
}

/// Forward dynamics (articulated-body algorithm, world frame), consistent with [`rnea`]: returns `q̈`
/// with `rnea(q, q̇, q̈) = τ` (armature enters the joint-space pivot `D_i`, friction is moved to the
/// right-hand side). Result in `data.ddq`.
pub fn aba<'a>(model: &Model, data: &'a mut Data, q: &[f64], qd: &[f64], tau: &[f64]) -> &'a [f64] {
    check(model, "qd", qd);
    check(model, "tau", tau);
    world_placements(model, data, q);
    world_inertias(model, data);
    let n = model.nv;
    let mut vw = V3::zeros();
    let mut vv = V3::zeros();
    for i in 0..n {
        let (sw, sv) = (data.world[i].s_w, data.world[i].s_v);
        vw += sw * qd[i];
        vv += sv * qd[i];
        let (cw, cv) = cross_m(&vw, &vv, &sw, &sv);
        let inertia = data.world[i].inertia;
        let (kn, kf) = inertia.mul(&vw, &vv);
        let (bn, bf) = cross_f(&vw, &vv, &kn, &kf);
        let ab = &mut data.aba[i];
        ab.ia = inertia6(&inertia);
        ab.pa = v6(&bn, &bf);
        ab.c = v6(&cw, &cv) * qd[i];
        ab.s = v6(&sw, &sv);
    }
    for i in (0..n).rev() {
        let ab = data.aba[i];
        let u_vec = ab.ia * ab.s;
        let d = ab.s.dot(&u_vec) + model.armature[i];
        let u = tau[i] - model.friction_j(i, qd[i]) - ab.s.dot(&ab.pa);
        data.aba[i].u_vec = u_vec;
        data.aba[i].d = d;
        data.aba[i].u = u;
        if i > 0 {
            let ia = ab.ia - u_vec * (u_vec.transpose() / d);
            let pa = ab.pa + ia * ab.c + u_vec * (u / d);
            data.aba[i - 1].ia += ia;
            data.aba[i - 1].pa += pa;
        }
    }
    let mut a = v6(&V3::zeros(), &(-model.gravity));
    for i in 0..n {
        let ab = &data.aba[i];
        let ap = a + ab.c;
        let qdd = (ab.u - ab.u_vec.dot(&ap)) / ab.d;
        a = ap + ab.s * qdd;
        data.ddq[i] = qdd;
    }
    &data.ddq
}

/// Analytic derivatives of [`rnea`] (world-frame recursion, see the crate docs): fills `data.tau`,
/// `data.dtau_dq`, `data.dtau_dqd` (friction included) and `data.dtau_dqdd` (`= M + diag(armature)`).
pub fn compute_rnea_derivatives(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) {
    check(model, "qd", qd);
    check(model, "qdd", qdd);
    world_placements(model, data, q);
    let n = model.nv;
    let mut vw = V3::zeros();
    let mut vv = V3::zeros();
    let mut aw = V3::zeros();
    let mut av = -model.gravity;
    for i in 0..n {
        let (sw, sv) = subspace(model, data, i);
        let inertia = model.inertias[i].transformed(&data.wr[i], &data.wp[i]);
        let (bw, bv) = cross_m(&vw, &vv, &sw, &sv);
        let (t1w, t1v) = cross_m(&aw, &av, &sw, &sv);
        let (t2w, t2v) = cross_m(&bw, &bv, &vw, &vv);
        let (gw, gv) = (t1w - t2w, t1v - t2v);
        vw += sw * qd[i];
        vv += sv * qd[i];
        aw += sw * qdd[i] + bw * qd[i];
        av += sv * qdd[i] + bv * qd[i];
        let (kn, kf) = inertia.mul(&vw, &vv);
        let (an, af) = inertia.mul(&aw, &av);
        let (xn, xf) = cross_f(&vw, &vv, &kn, &kf);
        // Q = [ω]× A - A [ω]× - (h uᵀ + u hᵀ - 2 (u·h) 1) - [k_n]×
        let om = skew(&vw);
        let uh = vv.dot(&inertia.h);
        let qm = om * inertia.i_o
            - inertia.i_o * om
            - (inertia.h * vv.transpose() + vv * inertia.h.transpose())
            + M3::identity() * (2.0 * uh)
            - skew(&kn);
        data.world[i] = WorldBody {
            s_w: sw,
            s_v: sv,
            inertia,
            composite: inertia,
            f_n: an + xn,
            f_f: af + xf,
            beta_w: bw,
            beta_v: bv,
            gamma_w: gw,
            gamma_v: gv,
            q: qm,
            p: kf,
        };
    }
    // Backward pass: composite quantities and the per-joint vectors ψ, χ, w, u.
    for i in (0..n).rev() {
        if i + 1 < n {
            let next = data.world[i + 1];
            let wb = &mut data.world[i];
            wb.composite = wb.composite.add(&next.composite);
            wb.f_n += next.f_n;
            wb.f_f += next.f_f;
            wb.q += next.q;
            wb.p += next.p;
        }
        let wb = data.world[i];
        data.tau[i] = dot6(&wb.s_w, &wb.s_v, &wb.f_n, &wb.f_f)
            + model.armature[i] * qdd[i]
            + model.friction_j(i, qd[i]);
    }
    for k in 0..n {
        let wk = data.world[k];
        let ic = &wk.composite;
        // ψ_k = I^c_k S_k; χ_k = B_kᵀ S_k = (Q_kᵀ S_ω + 2 P_k × S_v, 0)
        let (psi_n, psi_f) = ic.mul(&wk.s_w, &wk.s_v);
        let chi = wk.q.transpose() * wk.s_w + 2.0 * wk.p.cross(&wk.s_v);
        // w_k = S_k ×* F_k + I^c_k γ_k + B_k β_k ; B x = (Q x_ω, -2 P × x_ω)
        let (c1n, c1f) = cross_f(&wk.s_w, &wk.s_v, &wk.f_n, &wk.f_f);
        let (ign, igf) = ic.mul(&wk.gamma_w, &wk.gamma_v);
        let w_n = c1n + ign + wk.q * wk.beta_w;
        let w_f = c1f + igf - 2.0 * wk.p.cross(&wk.beta_w);
        // u_k = B_k S_k + 2 I^c_k β_k
        let (ibn, ibf) = ic.mul(&wk.beta_w, &wk.beta_v);
        let u_n = wk.q * wk.s_w + 2.0 * ibn;
        let u_f = -2.0 * wk.p.cross(&wk.s_w) + 2.0 * ibf;
        // Column k, rows j < k.
        for j in 0..k {
            let wj = &data.world[j];
            data.dtau_dq[(j, k)] = dot6(&wj.s_w, &wj.s_v, &w_n, &w_f);
            data.dtau_dqd[(j, k)] = dot6(&wj.s_w, &wj.s_v, &u_n, &u_f);
            let m = dot6(&wj.s_w, &wj.s_v, &psi_n, &psi_f);
            data.dtau_dqdd[(j, k)] = m;
            data.dtau_dqdd[(k, j)] = m;
        }
        // Row k, columns l <= k (entries with j = k >= l).
        for l in 0..=k {
            let wl = &data.world[l];
            data.dtau_dq[(k, l)] =
                dot6(&psi_n, &psi_f, &wl.gamma_w, &wl.gamma_v) + chi.dot(&wl.beta_w);
            data.dtau_dqd[(k, l)] =
                chi.dot(&wl.s_w) + 2.0 * dot6(&psi_n, &psi_f, &wl.beta_w, &wl.beta_v);
        }
        data.dtau_dqdd[(k, k)] = dot6(&wk.s_w, &wk.s_v, &psi_n, &psi_f) + model.armature[k];
        data.dtau_dqd[(k, k)] += model.friction_dqd(k, qd[k]);
    }
}

/// Kinetic energy `½ q̇ᵀ (M(q) + diag(armature)) q̇`, J.
pub fn kinetic_energy(model: &Model, data: &mut Data, q: &[f64], qd: &[f64]) -> f64 {
    check(model, "qd", qd);
    world_placements(model, data, q);
    world_inertias(model, data);
    let mut vw = V3::zeros();
    let mut vv = V3::zeros();
    let mut e = 0.0;
    for i in 0..model.nv {
        let wb = &data.world[i];
        vw += wb.s_w * qd[i];
        vv += wb.s_v * qd[i];
        let (kn, kf) = wb.inertia.mul(&vw, &vv);
        e += 0.5 * (dot6(&vw, &vv, &kn, &kf) + model.armature[i] * qd[i] * qd[i]);
    }
    e
}

/// Potential energy `-Σ_i m_i gᵀ c_i(q)` (zero at the base origin), J.
pub fn potential_energy(model: &Model, data: &mut Data, q: &[f64]) -> f64 {
    world_placements(model, data, q);
    let mut e = 0.0;
    for i in 0..model.nv {
        let inertia = &model.inertias[i];
        let hw = data.wr[i] * inertia.h + data.wp[i] * inertia.m;
        e -= model.gravity.dot(&hw);
    }
    e
}
