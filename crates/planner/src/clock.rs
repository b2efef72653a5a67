//! Thread CPU time, for latency measurements on a shared machine (wall time also counts the time
//! a thread spends descheduled).

/// CPU time consumed by the calling thread (s), from Linux `CLOCK_THREAD_CPUTIME_ID`; NaN when
/// the call fails (for example on a platform without that clock).
pub fn thread_cpu_time() -> f64 {
    #[repr(C)]
    struct Timespec {
        sec: i64,
        nsec: i64,
    }
    unsafe extern "C" {
        fn clock_gettime(clk: i32, ts: *mut Timespec) -> i32;
    }
    let mut ts = Timespec { sec: 0, nsec: 0 };
    // SAFETY: clock_gettime writes one timespec into the valid pointer; clock id 3 is
    // CLOCK_THREAD_CPUTIME_ID on Linux.
    let rc = unsafe { clock_gettime(3, &mut ts) };
    if rc != 0 {
        return f64::NAN;
    }
    ts.sec as f64 + ts.nsec as f64 * 1e-9
}

#[cfg(test)]
mod tests {
    #[test]
    fn thread_cpu_time_advances_with_work() {
        let t0 = super::thread_cpu_time();
        let mut x = 0.0f64;
        for i in 0..2_000_000 {
            x += (i as f64).sqrt();
        }
        std::hint::black_box(x);
        let t1 = super::thread_cpu_time();
        assert!(t0.is_finite() && t1 > t0, "{t0} -> {t1}");
    }
}
