//! Checks a UR-arm scenario's cell with the analytic UR IK: for every configuration, how many grid poses
//! of each box are reachable within limits, and the smallest distances to the three singularities and
//! to the joint limits over the pools (the numbers quoted in fixtures/scenarios/ur5e.toml).
//!
//! Run: `cargo run --release -p tomp-pipeline --example ur5e_cell [-- SCENARIO]` (default
//! fixtures/scenarios/ur5e.toml).

use tomp_active::build_pools;
use tomp_dynamics::ik::{Configuration, UrParameters};
use tomp_dynamics::{ChainSpec, Model};
use tomp_pipeline::scenario::Scenario;

fn main() {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let path = std::env::args()
        .nth(1)
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| root.join("fixtures/scenarios/ur5e.toml"));
    let mut sc = Scenario::from_toml_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let spec = ChainSpec {
        base: None,
        tip: sc.robot.tip.clone(),
    };
    let model =
        Model::from_urdf_file_with(path.parent().unwrap().join(&sc.robot.urdf), &spec).unwrap();
    let p = UrParameters::from_model(&model).unwrap();
    println!("{} ({}): {p:?}", sc.name, model.name);
    for config in Configuration::ALL {
        sc.robot.configuration = tomp_active::ConfigSpec {
            shoulder: match config.shoulder {
                tomp_dynamics::ik::Shoulder::Front => tomp_active::ShoulderSpec::Front,
                tomp_dynamics::ik::Shoulder::Back => tomp_active::ShoulderSpec::Back,
            },
            elbow: match config.elbow {
                tomp_dynamics::ik::Elbow::Up => tomp_active::ElbowSpec::Up,
                tomp_dynamics::ik::Elbow::Down => tomp_active::ElbowSpec::Down,
            },
            wrist: match config.wrist {
                tomp_dynamics::ik::Wrist::NoFlip => tomp_active::WristSpec::NoFlip,
                tomp_dynamics::ik::Wrist::Flip => tomp_active::WristSpec::Flip,
            },
        };
        print!("{config:?}:");
        for pool in build_pools(&sc, &model, "").unwrap().regions {
            // singularity margins: |sin θ3| (elbow), |sin θ5| (wrist), P5 · x1 (shoulder, m)
            let (mut s3, mut s5, mut sh, mut lim) = (1.0f64, 1.0f64, f64::INFINITY, f64::INFINITY);
            for q in &pool.q {
                let th = p.to_dh(q);
                s3 = s3.min(th[2].sin().abs());
                s5 = s5.min(th[4].sin().abs());
                let ahead = p.a2 * th[1].cos()
                    + p.a3 * (th[1] + th[2]).cos()
                    + p.d5 * (th[1] + th[2] + th[3]).sin();
                sh = sh.min(ahead.abs());
                for ((x, lo), hi) in q.iter().zip(&p.lower).zip(&p.upper) {
                    lim = lim.min(x - lo).min(hi - x);
                }
            }
            let mid = pool.q.len() / 2;
            print!(
                "  centre-ish q {:?} deg;",
                pool.q.get(mid).map(|q| q.map(|x| x.to_degrees().round()))
            );
            print!(
                "  {} {}/{} in pool, min |sin q3| {:.3}, min |sin q5| {:.3}, shoulder margin {:.3} m, limit margin {:.1} deg, spans {:?} deg;",
                pool.name,
                pool.q.len(),
                pool.tried,
                s3,
                s5,
                sh,
                lim.to_degrees(),
                pool.joint_span.map(|x| x.to_degrees().round())
            );
        }
        println!();
    }
    // the flags of UR's usual table-top posture (upper arm up, forearm forward, tool down)
    for q in [
        [0.0, -1.2, 1.5, -1.87, -1.57, 0.0],
        [0.0, -1.57, 1.57, -1.57, -1.57, 0.0],
    ] {
        println!(
            "q = {q:?}: {:?}, tool at {:?}",
            p.configuration(&q),
            p.forward(&q).translation.vector.as_slice()
        );
    }
}
