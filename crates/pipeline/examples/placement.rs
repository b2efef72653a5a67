//! Survey where the two 22 cm boxes can sit for the IRB 1100 fixture.
//!
//! Takes the out-feed region of `fixtures/scenarios/variable.toml` (7x7x5 grid x 5 orientations, tilts of
//! +-10 deg about X and Y) and moves its centre over a grid of candidate positions (or to the one given
//! on the command line). For each placement it reports the number of rejected poses, the smallest wrist
//! bend q5 over the pool (q5 = 0 is the wrist singularity: there the single-configuration pool jumps by
//! 180 deg in axes 4 and 6), the largest wrist-centre distance from axis 2 relative to the reach, and the
//! joint spans. Placements with rejections or beyond 95% of the reach are skipped in the survey.
//!
//! Run: `cargo run --release -p tomp-pipeline --example placement [-- X Y Z]`

use nalgebra::Vector3;
use tomp_active::{PoseSolver, RegionPool, build_region_pool};
use tomp_dynamics::Model;
use tomp_dynamics::ik::OpwParameters;
use tomp_pipeline::scenario::Scenario;

struct Row {
    centre: [f64; 3],
    rejected: usize,
    min_q5_deg: f64,
    reach_ratio: f64,
    spans_deg: [f64; 6],
}

fn main() {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let path = root.join("fixtures/scenarios/variable.toml");
    let sc = Scenario::from_toml_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let model = Model::from_urdf_file(path.parent().unwrap().join(&sc.robot.urdf)).unwrap();
    let params = OpwParameters::from_model(&model).unwrap();
    let reach = params.c2 + params.a2.hypot(params.c3);
    let mut solver = PoseSolver::new(&sc, &model).unwrap();
    let mut evaluate = |centre: [f64; 3]| -> Row {
        let mut r = sc.regions[1].clone();
        r.centre = Some(centre);
        let pool: RegionPool = build_region_pool(&r, &mut solver, None).unwrap();
        let min_q5 = pool.q.iter().map(|q| q[4]).fold(f64::INFINITY, f64::min);
        let dmax = pool
            .q
            .iter()
            .map(|q| {
                let p = params.forward(q);
                let c = p.translation.vector - p.rotation * Vector3::z() * params.c4;
                c.x.hypot(c.y).hypot(c.z - params.c1)
            })
            .fold(0.0f64, f64::max);
        Row {
            centre,
            rejected: pool.rejected.len(),
            min_q5_deg: min_q5.to_degrees(),
            reach_ratio: dmax / reach,
            spans_deg: pool.joint_span.map(|v| v.to_degrees().round()),
        }
    };
    let print = |r: &Row| {
        println!(
            "centre ({:.2}, {:.2}, {:.2}): rejected {:4}, min q5 {:5.1} deg, max reach {:3.0}%, spans (deg) {:?}",
            r.centre[0],
            r.centre[1],
            r.centre[2],
            r.rejected,
            r.min_q5_deg,
            100.0 * r.reach_ratio,
            r.spans_deg
        )
    };
    println!("reach (axis 2 to wrist centre) {reach:.4} m");
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("X Y Z in m"))
        .collect();
    if args.len() == 3 {
        print(&evaluate([args[0], args[1], args[2]]));
        return;
    }
    let mut rows = Vec::new();
    for xi in 0..=10 {
        for yi in 0..=8 {
            for zi in 0..=8 {
                let centre = [
                    0.04 * xi as f64,
                    0.12 + 0.04 * yi as f64,
                    0.16 + 0.04 * zi as f64,
                ];
                let row = evaluate(centre);
                if row.rejected == 0 && row.reach_ratio <= 0.95 {
                    rows.push(row);
                }
            }
        }
    }
    rows.sort_by(|a, b| b.min_q5_deg.total_cmp(&a.min_q5_deg));
    println!(
        "{} placements without rejections within 95% of the reach; best 20 by min q5:",
        rows.len()
    );
    for r in rows.iter().take(20) {
        print(r);
    }
}
