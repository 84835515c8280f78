//! The global allocator: mimalloc, told to keep freed memory mapped.
//!
//! A SAC update allocates and frees tensors of several megabytes dozens of times. With glibc's
//! allocator about 30% of an update went to page faults; mimalloc cut that, and turning off its
//! purging of freed pages (`purge_delay = -1`) removes most of the rest, because every update
//! reuses the same sizes. `adversar bench sac` measured both (see ARCHITECTURE.md, "Speed").

#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// `mi_option_purge_delay` in mimalloc v2's `mi_option_e` (mimalloc.h); libmimalloc-sys
/// names only some of the options.
const MI_OPTION_PURGE_DELAY: libmimalloc_sys::mi_option_t = 15;

/// Never return freed pages to the OS; they are reused by the next update of the same shape.
/// The process keeps its peak footprint, which for training is the replay buffer anyway.
/// `MIMALLOC_PURGE_DELAY` in the environment still wins, for experiments.
#[allow(unsafe_code)]
pub fn keep_freed_memory_mapped() {
    if std::env::var_os("MIMALLOC_PURGE_DELAY").is_some() {
        return;
    }
    // SAFETY: mi_option_set stores one integer in mimalloc's option table; it has no
    // preconditions, and this runs at the start of main before any other thread exists.
    unsafe { libmimalloc_sys::mi_option_set(MI_OPTION_PURGE_DELAY, -1) };
}
