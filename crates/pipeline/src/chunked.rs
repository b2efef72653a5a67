//! Chunked, resumable, shardable generation of dataset records by any solver.
//!
//! The caller provides the deterministic global query list and a solver; this module decides which
//! chunks the folder's shard still lacks, solves each chunk's queries in parallel (rayon) and writes
//! the chunk atomically before starting the next, so a kill loses at most the chunks in flight and a
//! rerun continues where it stopped. The resulting dataset does not depend on where it was
//! interrupted (tested below).

use crate::dataset::{self, DatasetError, DatasetMeta, Record};
use rayon::prelude::*;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

/// What a generation run did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct GenerateReport {
    /// Chunks this shard owns.
    pub owned_chunks: usize,
    /// Of those, already complete before this run (resumed).
    pub skipped_chunks: usize,
    /// Chunks written by this run.
    pub written_chunks: usize,
    /// Queries solved by this run (any status).
    pub solved_queries: usize,
    /// Of those, with a status other than solved.
    pub failed_queries: usize,
    /// True when stopped early through the `stop` flag.
    pub interrupted: bool,
}

/// Queries this shard still has to solve (for progress bars).
pub fn pending_queries(dir: &Path, meta: &DatasetMeta) -> Result<usize, DatasetError> {
    let done = if dir.join("chunks").exists() {
        dataset::completed_chunks(dir)?
    } else {
        Vec::new()
    };
    Ok(meta
        .owned_chunks()
        .into_iter()
        .filter(|c| done.binary_search(c).is_err())
        .map(|c| meta.chunk_range(c).len())
        .sum())
}

/// Generates (or resumes) the shard described by `meta` into `dir`.
///
/// `queries[i]` is global query `i` (length `meta.total_queries`). `solve(i, x)` returns the record
/// for query `i` (its `index` and `x` are overwritten with `i` and `x`). `progress()` is called
/// once per finished query from worker threads. When `stop` becomes true the run finishes the
/// chunk in flight and returns with `interrupted = true`.
pub fn generate<S, P>(
    dir: &Path,
    meta: &DatasetMeta,
    queries: &[Vec<f64>],
    solve: S,
    progress: P,
    stop: &AtomicBool,
) -> Result<GenerateReport, DatasetError>
where
    S: Fn(usize, &[f64]) -> Record + Sync,
    P: Fn() + Sync,
{
    if queries.len() != meta.total_queries {
        return Err(DatasetError::Invalid {
            path: dir.to_path_buf(),
            message: format!(
                "{} queries given, dataset.json says {}",
                queries.len(),
                meta.total_queries
            ),
        });
    }
    dataset::create_or_resume(dir, meta)?;
    let done = dataset::completed_chunks(dir)?;
    let owned = meta.owned_chunks();
    let mut report = GenerateReport {
        owned_chunks: owned.len(),
        ..Default::default()
    };
    for c in owned {
        if done.binary_search(&c).is_ok() {
            report.skipped_chunks += 1;
            continue;
        }
        if stop.load(Ordering::Relaxed) {
            report.interrupted = true;
            break;
        }
        let records: Vec<Record> = meta
            .chunk_range(c)
            .into_par_iter()
            .map(|i| {
                let mut r = solve(i, &queries[i]);
                r.index = i;
                r.x = queries[i].clone();
                progress();
                r
            })
            .collect();
        report.solved_queries += records.len();
        report.failed_queries += records
            .iter()
            .filter(|r| r.status != dataset::status::SOLVED)
            .count();
        dataset::write_chunk(dir, meta, c, &records)?;
        report.written_chunks += 1;
    }
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::{DATASET_VERSION, Dataset, status};
    use std::path::PathBuf;
    use std::sync::atomic::AtomicUsize;

    fn meta(total: usize) -> DatasetMeta {
        DatasetMeta {
            format: "tomp-dataset".into(),
            version: DATASET_VERSION,
            robot_name: "r".into(),
            urdf_sha256: "ab".into(),
            scenario: "t".into(),
            dof: 1,
            dt: 0.01,
            torque_scale: 1.0,
            total_queries: total,
            chunk_size: 4,
            shard: (0, 1),
            generator: serde_json::Value::Null,
        }
    }

    /// A deterministic stand-in solver: a cubic rest-to-rest motion, failing on every 5th query.
    fn solve(i: usize, x: &[f64]) -> Record {
        let (a, b) = (x[0], x[1]);
        if i % 5 == 4 {
            return Record {
                index: 0,
                x: vec![],
                status: status::INFEASIBLE,
                duration: f64::NAN,
                q: vec![],
                qd: vec![],
                qdd: vec![],
            };
        }
        let t_f = 0.1 + 0.05 * (b - a).abs();
        let n = (t_f / 0.01).ceil() as usize + 1;
        let mut r = Record {
            index: 0,
            x: vec![],
            status: status::SOLVED,
            duration: t_f,
            q: vec![],
            qd: vec![],
            qdd: vec![],
        };
        for k in 0..n {
            let s = (k as f64 * 0.01 / t_f).min(1.0);
            r.q.push(a + (b - a) * (3.0 * s * s - 2.0 * s * s * s));
            r.qd.push((b - a) * (6.0 * s - 6.0 * s * s) / t_f);
            r.qdd.push((b - a) * (6.0 - 12.0 * s) / (t_f * t_f));
        }
        r
    }

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("tomp-gen-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn resumed_generation_equals_uninterrupted() {
        let total = 22;
        let queries: Vec<Vec<f64>> = (0..total)
            .map(|i| vec![i as f64 * 0.1, 1.0 - i as f64 * 0.05, 0.5])
            .collect();
        let m = meta(total);
        let never = AtomicBool::new(false);

        let full = tmp("full");
        let r = generate(&full, &m, &queries, solve, || {}, &never).unwrap();
        assert_eq!(r.written_chunks, 6);
        assert_eq!(r.failed_queries, 4);

        // Interrupt after the second chunk (the flag is raised from the progress callback), then resume.
        let part = tmp("part");
        let count = AtomicUsize::new(0);
        let stop = AtomicBool::new(false);
        let r1 = generate(
            &part,
            &m,
            &queries,
            solve,
            || {
                if count.fetch_add(1, Ordering::SeqCst) + 1 == 6 {
                    stop.store(true, Ordering::SeqCst);
                }
            },
            &stop,
        )
        .unwrap();
        assert!(r1.interrupted);
        assert_eq!(r1.written_chunks, 2);
        assert_eq!(pending_queries(&part, &m).unwrap(), total - 8);
        assert!(Dataset::open(&part, true).is_err());
        let r2 = generate(&part, &m, &queries, solve, || {}, &never).unwrap();
        assert_eq!((r2.skipped_chunks, r2.written_chunks), (2, 4));

        let a = Dataset::open(&full, true).unwrap();
        let b = Dataset::open(&part, true).unwrap();
        assert_eq!(a.records.len(), total);
        for (x, y) in a.records.iter().zip(&b.records) {
            assert_eq!(x.index, y.index);
            assert_eq!(x.status, y.status);
            assert_eq!(x.duration.to_bits(), y.duration.to_bits());
            assert_eq!((&x.x, &x.q, &x.qd, &x.qdd), (&y.x, &y.q, &y.qd, &y.qdd));
        }
        // Byte-identical chunk files.
        for c in 0..m.chunk_count() {
            for f in [
                "x.npy",
                "q.npy",
                "status.npy",
                "duration.npy",
                "offsets.npy",
            ] {
                let p = format!("chunks/c{c:06}/{f}");
                assert_eq!(
                    std::fs::read(full.join(&p)).unwrap(),
                    std::fs::read(part.join(&p)).unwrap(),
                    "{p}"
                );
            }
        }
        let _ = std::fs::remove_dir_all(full);
        let _ = std::fs::remove_dir_all(part);
    }

    #[test]
    fn shards_partition_the_work() {
        let total = 19;
        let queries: Vec<Vec<f64>> = (0..total).map(|i| vec![i as f64, 0.0, 0.0]).collect();
        let never = AtomicBool::new(false);
        let mut seen = 0;
        let dirs: Vec<PathBuf> = (0..3).map(|k| tmp(&format!("sh{k}"))).collect();
        for (k, d) in dirs.iter().enumerate() {
            let mut m = meta(total);
            m.shard = (k, 3);
            let r = generate(d, &m, &queries, solve, || {}, &never).unwrap();
            seen += r.solved_queries;
        }
        assert_eq!(seen, total);
        let out = tmp("shmerged");
        dataset::merge(&dirs, &out).unwrap();
        assert_eq!(Dataset::open(&out, true).unwrap().records.len(), total);
        for d in dirs.iter().chain([&out]) {
            let _ = std::fs::remove_dir_all(d);
        }
    }
}
