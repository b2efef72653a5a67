//! Round trip of six real torque-limited time-optimal trajectories of the IRB1100 (from the tomp
//! ground-truth dataset, "fixed" scenario, 4 ms samples, jerk limit 5000 rad/s³), stored in
//! `tests/data/irb1100_fixed_6.bin` (`u64` count, then per trajectory `u64` samples `k`, `f64`
//! duration, `k x 6` positions, velocities, accelerations; little endian; last sample at `T`).

use tomp_dmp3::{Centres, DecodeOptions, Demo, Dmp, Settings, Trajectory};

const DATA: &[u8] = include_bytes!("data/irb1100_fixed_6.bin");

fn load() -> Vec<Trajectory> {
    let mut pos = 0;
    let mut next = |cnt: usize| -> Vec<[u8; 8]> {
        let v = DATA[pos..pos + 8 * cnt]
            .chunks_exact(8)
            .map(|c| c.try_into().unwrap())
            .collect();
        pos += 8 * cnt;
        v
    };
    let n = u64::from_le_bytes(next(1)[0]) as usize;
    (0..n)
        .map(|_| {
            let k = u64::from_le_bytes(next(1)[0]) as usize;
            let t = f64::from_le_bytes(next(1)[0]);
            let mut f = |cnt| {
                next(cnt)
                    .into_iter()
                    .map(f64::from_le_bytes)
                    .collect::<Vec<_>>()
            };
            let (q, qd, qdd) = (f(k * 6), f(k * 6), f(k * 6));
            Trajectory {
                dof: 6,
                times: (0..k)
                    .map(|i| if i + 1 == k { t } else { i as f64 * 0.004 })
                    .collect(),
                q,
                qd,
                qdd,
                jerk: vec![0.0; k * 6],
            }
        })
        .collect()
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}

/// (max position error, max acceleration error / peak) over the six trajectories.
fn worst(dmp: &Dmp, trajs: &[Trajectory]) -> (f64, f64) {
    let (mut p, mut a) = (0.0f64, 0.0f64);
    for t in trajs {
        let demo = Demo {
            jerk: None,
            ..Demo::from_trajectory(t)
        };
        let prim = dmp.encode(&demo).unwrap();
        let dec = dmp.decode(&prim, &DecodeOptions::default()).unwrap();
        assert_eq!(dec.times.len(), t.times.len());
        let k = dec.len() - 1;
        for j in 0..6 {
            assert!((dec.q_at(k, j) - t.q_at(k, j)).abs() < 1e-9);
            assert!(dec.qd[k * 6 + j].abs() < 1e-9);
        }
        let peak = t.qdd.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        p = p.max(max_abs_diff(&dec.q, &t.q));
        a = a.max(max_abs_diff(&dec.qdd, &t.qdd) / peak);
    }
    (p, a)
}

#[test]
fn clustered_default_beats_uniform_centres_on_real_time_optimal_trajectories() {
    let trajs = load();
    assert_eq!(trajs.len(), 6);
    let (pc, ac) = worst(&Dmp::new(Settings::default()).unwrap(), &trajs);
    let (pu, au) = worst(
        &Dmp::new(Settings {
            centres: Centres::Uniform,
            ..Settings::default()
        })
        .unwrap(),
        &trajs,
    );
    // 1020 real trajectories (crate docs): clustered 6.2% median, 8.9% worst; uniform 7.5%, 12.1%.
    assert!(pc < 1e-3 && pu < 1e-3, "{pc} {pu}");
    assert!(ac < 0.09, "clustered acceleration error {ac}");
    assert!(ac < au, "clustered {ac} vs uniform {au}");
    assert!(pc < pu, "clustered {pc} vs uniform {pu}");
}
