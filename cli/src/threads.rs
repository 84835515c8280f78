//! The process's thread policy for candle's CPU kernels, set once at the start of `main`.
//!
//! candle splits each matmul across `RAYON_NUM_THREADS` rayon threads and runs its element-wise
//! kernels on its own worker pool of `CANDLE_NUM_THREADS` (default: the same number). At the
//! learner's sizes a matmul split across threads is slower than one thread, while the custom ops
//! (the critic and policy kernels under `adversar::sac`, one net or agent per task) and the
//! element-wise kernels scale over candle's pool. When this policy was introduced,
//! `adversar bench sac` measured the full reference update at 58.8 ms with candle's defaults on
//! 2 threads and 48.3 ms with it. So the thread count a user asks for goes to candle's pool, and
//! every matmul runs on one thread.

/// The thread count a user asks for: `RAYON_NUM_THREADS` (the documented knob), else every core.
pub fn requested() -> usize {
    std::env::var("RAYON_NUM_THREADS")
        .ok()
        .and_then(|s| s.parse().ok())
        .filter(|&n| n > 0)
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

/// Points candle's pool at the requested thread count and its matmuls at one thread. A
/// `CANDLE_NUM_THREADS` already in the environment is left as it is, for experiments.
#[allow(unsafe_code)]
pub fn configure() {
    if std::env::var_os("CANDLE_NUM_THREADS").is_some() {
        return;
    }
    let n = requested();
    // SAFETY: this runs first thing in main, before any other thread exists, so nothing reads
    // the environment concurrently.
    unsafe {
        std::env::set_var("CANDLE_NUM_THREADS", n.to_string());
        std::env::set_var("RAYON_NUM_THREADS", "1");
    }
}

/// The thread count candle's kernels use once [`configure`] has run.
pub fn in_use() -> usize {
    std::env::var("CANDLE_NUM_THREADS").ok().and_then(|s| s.parse().ok()).filter(|&n| n > 0).unwrap_or_else(requested)
}
