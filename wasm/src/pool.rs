//! The kernels' task pool in a wasm build with threads (`+atomics`, shared memory): Web Workers
//! that the page starts run `poolWorker`, and the thread that trains lends the pool to the core
//! (`adversar::sac::lend_task_pool`), so the critic's and the policies' blocks run on every core.
//!
//! The caller of a run works on its own tasks too and returns only once each has returned, so
//! workers that start late, or never, make it slower, never wrong; how the kernels cut their work
//! does not depend on the pool, so a seed gives the same run on any number of workers.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex, PoisonError};

use adversar::sac::TaskPool;
use wasm_bindgen::prelude::*;

/// One run's tasks: the next index to take, and how many have not returned.
struct Job {
    /// The run's closure, its lifetime erased: [`Pool::run`] returns only after every call to it
    /// has returned, and no call starts once `next` has passed `n`.
    task: *const (dyn Fn(usize) + Sync),
    n: usize,
    next: AtomicUsize,
    pending: AtomicUsize,
    finished: (Mutex<bool>, Condvar),
}

// SAFETY: `task` points at a `Sync` closure that outlives every call through it (see `Job::task`).
#[allow(unsafe_code)]
unsafe impl Send for Job {}
// SAFETY: as above; the other fields are atomics and a mutex.
#[allow(unsafe_code)]
unsafe impl Sync for Job {}

impl Job {
    /// Takes and runs tasks until none is left; the one that runs the last wakes the caller.
    fn work(&self) {
        loop {
            let i = self.next.fetch_add(1, Ordering::Relaxed);
            if i >= self.n {
                return;
            }
            #[allow(unsafe_code)]
            // SAFETY: `i < n`, so the run has not returned and the closure is alive.
            unsafe {
                (*self.task)(i)
            };
            if self.pending.fetch_sub(1, Ordering::AcqRel) == 1 {
                let (done, wake) = &self.finished;
                *done.lock().unwrap_or_else(PoisonError::into_inner) = true;
                wake.notify_all();
            }
        }
    }

    fn has_work(&self) -> bool {
        self.next.load(Ordering::Relaxed) < self.n
    }
}

/// The pool: the current job and the workers' wake-up.
struct Pool {
    job: Mutex<Option<Arc<Job>>>,
    posted: Condvar,
    workers: AtomicUsize,
}

static POOL: Pool = Pool { job: Mutex::new(None), posted: Condvar::new(), workers: AtomicUsize::new(0) };

impl TaskPool for Pool {
    fn run(&self, n: usize, task: &(dyn Fn(usize) + Sync)) {
        if n <= 1 || self.workers.load(Ordering::Relaxed) == 0 {
            (0..n).for_each(task);
            return;
        }
        #[allow(unsafe_code)]
        // SAFETY: only the lifetime is erased; see `Job::task` for why no call outlives it.
        let task: *const (dyn Fn(usize) + Sync) = unsafe { std::mem::transmute(task) };
        let job = Arc::new(Job {
            task,
            n,
            next: AtomicUsize::new(0),
            pending: AtomicUsize::new(n),
            finished: (Mutex::new(false), Condvar::new()),
        });
        *self.job.lock().unwrap_or_else(PoisonError::into_inner) = Some(Arc::clone(&job));
        self.posted.notify_all();
        job.work();
        let (done, wake) = &job.finished;
        let mut done = done.lock().unwrap_or_else(PoisonError::into_inner);
        while !*done {
            done = wake.wait(done).unwrap_or_else(PoisonError::into_inner);
        }
    }
}

/// Lends the pool to the core's kernels (once; later calls do nothing). Call it on the thread
/// that trains or evaluates: it waits for the workers, which the page's main thread may not do.
#[wasm_bindgen(js_name = lendPool)]
pub fn lend_pool() {
    adversar::sac::lend_task_pool(&POOL);
}

/// A worker's whole life: waits for tasks and runs them, never returning. Run it in a Web Worker
/// that instantiated this module on the page's shared memory.
#[wasm_bindgen(js_name = poolWorker)]
pub fn pool_worker() {
    POOL.workers.fetch_add(1, Ordering::Relaxed);
    loop {
        let job = {
            let mut current = POOL.job.lock().unwrap_or_else(PoisonError::into_inner);
            loop {
                match current.as_ref() {
                    Some(job) if job.has_work() => break Arc::clone(job),
                    _ => current = POOL.posted.wait(current).unwrap_or_else(PoisonError::into_inner),
                }
            }
        };
        job.work();
    }
}

/// How many workers have joined the pool.
#[wasm_bindgen(js_name = poolWorkers)]
pub fn pool_workers() -> u32 {
    POOL.workers.load(Ordering::Relaxed) as u32
}
