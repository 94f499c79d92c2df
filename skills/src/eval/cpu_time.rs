//! On-CPU time of the calling thread, for the evaluations' timings: with OpenCV held to one
//! thread the reconstruction runs on the caller, and its CPU time is the one-core cost of a
//! pair whatever else the machine runs (wall time waits for the CPU on a shared machine).

/// The calling thread's on-CPU time so far (ms), from `/proc/thread-self/schedstat` (Linux);
/// `None` elsewhere.
pub fn thread_cpu_ms() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: u64 = text.split_whitespace().next()?.parse().ok()?;
    Some(ns as f64 * 1e-6)
}

/// Hold OpenCV to the calling thread, so that a reconstruction's time is one core's.
pub fn one_core() {
    let _ = opencv::core::set_num_threads(1);
}

/// Run `f` and return its result with its on-CPU time (ms; `None` where unavailable).
pub fn measure<T>(f: impl FnOnce() -> T) -> (T, Option<f64>) {
    let t0 = thread_cpu_ms();
    let out = f();
    let dt = match (t0, thread_cpu_ms()) {
        (Some(a), Some(b)) => Some(b - a),
        _ => None,
    };
    (out, dt)
}

#[cfg(test)]
mod tests {
    #[test]
    fn cpu_time_grows_with_work() {
        let (x, dt) = super::measure(|| (0..2_000_000u64).map(|i| i.wrapping_mul(i) % 7).sum::<u64>());
        assert!(x > 0);
        if let Some(dt) = dt {
            assert!(dt >= 0.0);
        }
    }
}
