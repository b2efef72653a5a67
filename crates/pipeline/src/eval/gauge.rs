//! A gauge of the machine's speed during a latency measurement.
//!
//! A shared machine (a VM whose host runs other guests) has phases in which every plan is slower
//! by the same factor, for seconds at a time; a p99 over a run then says as much about the phase
//! as about the planner. The measurement plans one fixed query again after every timed call (the
//! gauge, not counted). With \(g_i\) the gauge's time after call \(i\) and \(g_f\) its fast time
//! (the 5th percentile of all \(g_i\), or one from an earlier run), the relative speed around call
//! \(i\) is \(\rho_i = \operatorname{median}(g_{i-8}, \dots, g_{i+8}) / g_f\), and
//! \(t_i / \rho_i\) is what call \(i\) would have taken in the fast phase. The raw times stay the
//! measurement; the normalised ones say how much of a tail is the machine's.

use super::report::{Latency, latency};
use serde::{Deserialize, Serialize};

/// Gauges on each side of a call whose median is the machine's speed around it.
const HALF_WINDOW: usize = 8;

/// What the gauge saw, and the latency normalised by it.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Gauge {
    /// Index of the gauge query in the measured list.
    pub query: usize,
    /// The gauge's fast time (µs, thread CPU): its 5th percentile over the run, or given.
    pub fast_us: f64,
    /// The gauge relative to `fast_us` over the run.
    pub relative: Spread,
    /// The timed calls, each divided by the relative gauge around it (µs).
    pub normalised: Latency,
}

/// Median, 90th percentile (a tenth of the run in a slow phase or more) and maximum.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct Spread {
    /// Median.
    pub median: f64,
    /// 90th percentile (nearest rank).
    pub p90: f64,
    /// Maximum.
    pub max: f64,
}

/// `times[i]` (µs) divided by the relative speed around call `i`, with `gauges[i]` the gauge's
/// time right after call `i` (`times` and `gauges` of the same length, non-finite entries of
/// `times` skipped). `fast` overrides the fast time (else the gauges' 5th percentile). `None`
/// when there is no finite positive gauge.
pub fn normalise(query: usize, times: &[f64], gauges: &[f64], fast: Option<f64>) -> Option<Gauge> {
    assert_eq!(times.len(), gauges.len(), "one gauge per timed call");
    let mut sorted: Vec<f64> = gauges
        .iter()
        .copied()
        .filter(|g| g.is_finite() && *g > 0.0)
        .collect();
    if sorted.is_empty() {
        return None;
    }
    sorted.sort_by(f64::total_cmp);
    let fast = fast.unwrap_or_else(|| sorted[((sorted.len() - 1) as f64 * 0.05).round() as usize]);
    let around = |i: usize| {
        let (lo, hi) = (
            i.saturating_sub(HALF_WINDOW),
            (i + HALF_WINDOW + 1).min(gauges.len()),
        );
        let mut w: Vec<f64> = gauges[lo..hi]
            .iter()
            .copied()
            .filter(|g| g.is_finite() && *g > 0.0)
            .collect();
        w.sort_by(f64::total_cmp);
        (!w.is_empty()).then(|| w[(w.len() - 1) / 2] / fast)
    };
    let normalised: Vec<f64> = times
        .iter()
        .enumerate()
        .filter(|(_, t)| t.is_finite())
        .filter_map(|(i, &t)| around(i).map(|rho| t / rho))
        .collect();
    let at = |q: f64| {
        sorted[((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len()) - 1] / fast
    };
    Some(Gauge {
        query,
        fast_us: fast,
        relative: Spread {
            median: at(0.5),
            p90: at(0.9),
            max: at(1.0),
        },
        normalised: latency(&normalised),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A machine twice as slow in the second half of the run, and calls that are all the same
    /// work: every normalised time is the fast phase's (the window's median switches with the
    /// phase at the call where the phase changes).
    #[test]
    fn a_slow_phase_is_divided_out() {
        let gauges: Vec<f64> = (0..100).map(|i| if i < 50 { 1.0 } else { 2.0 }).collect();
        let times: Vec<f64> = gauges.iter().map(|g| 100.0 * g).collect();
        let g = normalise(3, &times, &gauges, None).unwrap();
        assert_eq!(g.fast_us, 1.0);
        assert_eq!(g.query, 3);
        assert_eq!((g.normalised.median, g.normalised.max), (100.0, 100.0));
        assert_eq!(
            (g.relative.median, g.relative.p90, g.relative.max),
            (1.0, 2.0, 2.0)
        );
        // Without the gauge the same calls read 100 and 200.
        assert_eq!(latency(&times).max, 200.0);
        // Given a fast time from an earlier run (here: the slow one), everything is relative to it.
        let g = normalise(3, &times, &gauges, Some(2.0)).unwrap();
        assert_eq!(g.normalised.median, 200.0);
        assert_eq!(g.relative.median, 0.5);
        // Refused calls (NaN) are skipped; no usable gauge gives nothing.
        let mut t = times.clone();
        t[10] = f64::NAN;
        assert!(
            normalise(0, &t, &gauges, None)
                .unwrap()
                .normalised
                .max
                .is_finite()
        );
        assert!(normalise(0, &times, &vec![f64::NAN; 100], None).is_none());
    }
}
