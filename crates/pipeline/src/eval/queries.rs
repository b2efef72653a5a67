//! Random test queries inside (or beside) the scenario's boxes.

use crate::error::{Context, Result, bail};
use crate::scenario::Loaded;
use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;
use tomp_active::{PoseOutcome, PoseSolver};

/// Random test queries inside the boxes (IK with the scenario's configuration).
pub fn test_queries(l: &Loaded, count: usize, seed: u64) -> Result<Vec<Vec<f64>>> {
    queries_around(l, count, seed, [0.0; 3])
}

/// Random queries inside the boxes moved by `offset` (m).
pub(crate) fn queries_around(
    l: &Loaded,
    count: usize,
    seed: u64,
    offset: [f64; 3],
) -> Result<Vec<Vec<f64>>> {
    let mut solver = PoseSolver::new(&l.scenario, &l.model)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let masses = &l.scenario.payloads.masses_kg;
    let mut out = Vec::with_capacity(count);
    let mut tries = 0usize;
    while out.len() < count {
        tries += 1;
        if tries > 100 * count + 1000 {
            bail!(
                "only {} of {count} random test poses were reachable; check the boxes",
                out.len()
            );
        }
        let mut x = Vec::with_capacity(2 * l.model.nv + 1);
        let mut ok = true;
        for (r, region) in l.scenario.regions.iter().enumerate() {
            let c = region.min_corner();
            let p: Vec<f64> = (0..3)
                .map(|k| c[k] + offset[k] + region.size[k] * rng.random::<f64>())
                .collect();
            let rots = region.orientation.rotations();
            let rot = rots[rng.random_range(0..rots.len())];
            let pose = Isometry3::from_parts(
                Translation3::new(p[0], p[1], p[2]),
                UnitQuaternion::from_rotation_matrix(&rot),
            );
            // The scenario's IK solver (OPW, UR or numeric), the 2π-equivalent nearest the pool's
            // first point, so test queries sit on the pools' branch.
            let reference = &l.pools.regions[r].q[0];
            match solver.solve(&pose, Some(reference))? {
                PoseOutcome::Solved(q) => x.extend_from_slice(&q),
                _ => ok = false,
            }
        }
        if ok {
            x.push(masses[rng.random_range(0..masses.len())]);
            out.push(x);
        }
    }
    Ok(out)
}

/// The queries with every start joint moved by a uniform draw in `[-amplitude, amplitude]`
/// (rad), as a start read from encoders is, and kept within the joint limits `lower..upper`
/// (a controller does not ask from beyond them). Seeded: the same queries, amplitude and seed
/// give the same starts. `amplitude = 0` returns the queries unchanged.
pub fn perturb_starts(
    queries: &[Vec<f64>],
    lower: &[f64],
    upper: &[f64],
    amplitude: f64,
    seed: u64,
) -> Vec<Vec<f64>> {
    let d = lower.len();
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5741_5254_4e4f_4953);
    queries
        .iter()
        .map(|x| {
            let mut y = x.clone();
            if amplitude > 0.0 {
                for j in 0..d {
                    let e = amplitude * (2.0 * rng.random::<f64>() - 1.0);
                    y[j] = (x[j] + e).clamp(lower[j], upper[j]);
                }
            }
            y
        })
        .collect()
}

/// Test queries from a text file: one query a line, `2 dof + 1` numbers x = (q_start, q_goal,
/// payload mass) separated by commas or white space (rad, rad, kg); empty lines, lines starting
/// with `#` and a first line that is not numeric (a CSV header) are skipped. Errors name the
/// file, the line and the field.
pub fn read_queries(path: &Path, dof: usize) -> Result<Vec<Vec<f64>>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let n = 2 * dof + 1;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|f| !f.is_empty())
            .collect();
        let parsed: std::result::Result<Vec<f64>, _> =
            fields.iter().map(|f| f.parse::<f64>()).collect();
        let x = match parsed {
            Ok(x) => x,
            Err(_) if out.is_empty() && i == 0 => continue, // a header line
            Err(_) => {
                let bad = fields.iter().position(|f| f.parse::<f64>().is_err());
                bail!(
                    "{}:{}: field {} ({:?}) is not a number",
                    path.display(),
                    i + 1,
                    bad.map_or(0, |b| b + 1),
                    bad.map_or("", |b| fields[b])
                );
            }
        };
        if x.len() != n {
            bail!(
                "{}:{}: {} numbers, a query of this {dof}-joint robot has {n} (q_start, q_goal, payload)",
                path.display(),
                i + 1,
                x.len()
            );
        }
        if let Some(k) = x.iter().position(|v| !v.is_finite()) {
            bail!(
                "{}:{}: field {} is not finite",
                path.display(),
                i + 1,
                k + 1
            );
        }
        out.push(x);
    }
    if out.is_empty() {
        bail!("{}: no queries", path.display());
    }
    Ok(out)
}
