//! What the hand-written custom ops share: independent tasks on candle's CPU worker pool, their
//! per-task output blocks, and reading a tensor's storage in a backward pass.

use std::borrow::Cow;
use std::sync::{Mutex, MutexGuard, OnceLock, PoisonError};

use candle_core::backend::BackendStorage;
use candle_core::{CpuStorage, Layout, Storage};

/// Threads a front end lends the kernels where candle has none: in wasm, candle's pool is the
/// calling thread alone, and a page with shared memory can offer its own workers.
pub trait TaskPool: Sync {
    /// Runs `task(i)` once for every `i in 0..n`, in any order and on any of its threads, and
    /// returns once all have returned.
    fn run(&self, n: usize, task: &(dyn Fn(usize) + Sync));
}

static LENT: OnceLock<&'static dyn TaskPool> = OnceLock::new();

/// Lends the kernels `pool` for the rest of the process; false (and nothing changed) when one was
/// lent before. How the kernels cut their work never depends on it, so results do not either.
pub fn lend_task_pool(pool: &'static dyn TaskPool) -> bool {
    LENT.set(pool).is_ok()
}

/// Runs `f(i)` for `i in 0..n` on the lent pool if there is one, else on candle's CPU worker
/// pool: the threads candle's own element-wise kernels run on (`CANDLE_NUM_THREADS`, else
/// `RAYON_NUM_THREADS`; the calling thread alone in wasm). Core spawns no thread of its own.
pub(crate) fn for_each_task(n: usize, f: impl Fn(usize) + Sync) {
    match LENT.get() {
        Some(pool) => pool.run(n, &f),
        None => candle_core::utils::barrier_pool().execute_chunked(n, |tasks| tasks.for_each(&f)),
    }
}

/// The fewest tasks a kernel's pass aims for, whatever the thread count: a pass over fewer
/// independent items (nets, agents) cuts each into blocks of samples. 8 keeps 8 threads busy;
/// a larger cut of many items only adds per-product overhead.
const MIN_TASKS: usize = 8;

/// The fewest samples in a block: smaller blocks cost more in per-product overhead than a
/// second thread gains (a quick-preset batch of 256 is cut in two at most).
const MIN_ROWS: usize = 128;

/// Into how many blocks to cut each of `items` independent items over a batch of `batch`
/// samples: enough for [`MIN_TASKS`] tasks, none smaller than [`MIN_ROWS`] samples. It depends on
/// the shapes alone, never on the thread count, so a run is the same on any number of threads.
pub(crate) fn blocks_per_item(items: usize, batch: usize) -> usize {
    MIN_TASKS.div_ceil(items.max(1)).min(batch / MIN_ROWS).max(1)
}

/// The element counts of `rows` rows of `cols` elements cut into blocks of `block` rows (the
/// last block shorter), for [`super::gemm::fresh_blocks`].
pub(crate) fn block_lens(rows: usize, block: usize, cols: usize) -> Vec<usize> {
    (0..rows.div_ceil(block)).map(|i| block_rows(rows, block, i) * cols).collect()
}

/// The rows in block `i` of `rows` rows cut into blocks of `block`.
pub(crate) fn block_rows(rows: usize, block: usize, i: usize) -> usize {
    (rows - i * block).min(block)
}

/// Locks a task's own output block (never contended: each block belongs to one task).
pub(crate) fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// A task's output block once every task is done.
pub(crate) fn into_inner<T>(m: Mutex<T>) -> T {
    m.into_inner().unwrap_or_else(PoisonError::into_inner)
}

/// The elements of a CPU f32 tensor's storage in logical order (borrowed when contiguous).
pub(crate) fn cpu_f32<'a>(s: &'a Storage, l: &Layout) -> candle_core::Result<Cow<'a, [f32]>> {
    match s {
        Storage::Cpu(s) => read_f32(s, l, "adversar custom op"),
        other => Err(candle_core::Error::Msg(format!(
            "custom op: {:?} tensors are not supported",
            other.device().location()
        ))),
    }
}

fn f32_slice<'a>(s: &'a CpuStorage, op: &'static str) -> candle_core::Result<&'a [f32]> {
    match s {
        CpuStorage::F32(v) => Ok(v),
        other => Err(candle_core::Error::UnsupportedDTypeForOp(other.dtype(), op)),
    }
}

/// The elements of `s` in `l`'s logical order: borrowed when contiguous, gathered otherwise.
pub(super) fn read_f32<'a>(s: &'a CpuStorage, l: &Layout, op: &'static str) -> candle_core::Result<Cow<'a, [f32]>> {
    let v = f32_slice(s, op)?;
    if let Some((start, end)) = l.contiguous_offsets() {
        return Ok(Cow::Borrowed(&v[start..end]));
    }
    let mut out = Vec::with_capacity(l.shape().elem_count());
    for_each_block(l, |start, len| out.extend_from_slice(&v[start..start + len]));
    Ok(Cow::Owned(out))
}

/// Calls `f(start, len)` for each run of `l` along its last dimension, in logical order
/// (runs of length 1 when the last stride is not 1). candle keeps its own block iterator private.
fn for_each_block(l: &Layout, mut f: impl FnMut(usize, usize)) {
    let (dims, stride) = (l.dims(), l.stride());
    if l.shape().elem_count() == 0 {
        return;
    }
    let Some((&last, outer)) = dims.split_last() else {
        return f(l.start_offset(), 1);
    };
    let (len, step) = if stride[dims.len() - 1] == 1 { (last, 0) } else { (1, stride[dims.len() - 1]) };
    let mut index = vec![0usize; outer.len()];
    loop {
        let base = l.start_offset() + index.iter().zip(stride).map(|(i, s)| i * s).sum::<usize>();
        if len == last {
            f(base, len);
        } else {
            for k in 0..last {
                f(base + k * step, 1);
            }
        }
        // Odometer over the outer dimensions, last one fastest.
        let mut d = outer.len();
        loop {
            if d == 0 {
                return;
            }
            d -= 1;
            index[d] += 1;
            if index[d] < outer[d] {
                break;
            }
            index[d] = 0;
        }
    }
}
