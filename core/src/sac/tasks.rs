//! What the hand-written custom ops share: independent tasks on candle's CPU worker pool, their
//! per-task output blocks, and reading a tensor's storage in a backward pass.

use std::borrow::Cow;
use std::sync::{Mutex, MutexGuard, PoisonError};

use candle_core::{Layout, Storage};

use super::relu::read_f32;

/// Runs `f(i)` for `i in 0..n` on candle's CPU worker pool: the threads candle's own element-wise
/// kernels run on (`CANDLE_NUM_THREADS`, else `RAYON_NUM_THREADS`; the calling thread alone in
/// wasm). Core spawns no thread of its own.
pub(super) fn for_each_task(n: usize, f: impl Fn(usize) + Sync) {
    candle_core::utils::barrier_pool().execute_chunked(n, |tasks| tasks.for_each(&f));
}

/// Locks a task's own output block (never contended: each block belongs to one task).
pub(super) fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// The elements of a CPU f32 tensor's storage in logical order (borrowed when contiguous).
pub(super) fn cpu_f32<'a>(s: &'a Storage, l: &Layout) -> candle_core::Result<Cow<'a, [f32]>> {
    match s {
        Storage::Cpu(s) => read_f32(s, l, "adversar custom op"),
        other => Err(candle_core::Error::Msg(format!(
            "custom op: {:?} tensors are not supported",
            other.device().location()
        ))),
    }
}
