//! How the process keeps the memory it frees: a batch runs thousands of cases one after
//! another on each thread, each allocating and freeing some megabytes (the solver's samples,
//! the output channels at every sample, the filtered histories). glibc's allocator returns
//! freed memory at the top of a heap to the system once more than its trim threshold
//! (128 KiB at first) is free, and serves large blocks by `mmap`, so every case faulted its
//! megabytes in again: on the 1000-case sweep of docs/performance.md 4.3 ms of system time
//! a case (12 % of its CPU time), against 0.6-1.4 ms with the memory kept.

/// glibc's `mallopt` parameter of the trim threshold.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
const M_TRIM_THRESHOLD: std::ffi::c_int = -1;
/// glibc's `mallopt` parameter of the size from which blocks are served by `mmap`.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
const M_MMAP_THRESHOLD: std::ffi::c_int = -3;

#[cfg(all(target_os = "linux", target_env = "gnu"))]
extern "C" {
    fn mallopt(param: std::ffi::c_int, value: std::ffi::c_int) -> std::ffi::c_int;
}

/// Free memory the process keeps for its next allocations instead of returning it (glibc:
/// trim threshold 1 GiB); blocks below 32 MiB come from the heap, not from `mmap`. The
/// process then holds its peak heap until it ends. Elsewhere than Linux with glibc, nothing.
/// Call it at the start of the program, before other threads exist.
pub fn keep_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: `mallopt` only sets allocator parameters; it is called with parameters and
    // values glibc documents, and glibc serialises it against allocations itself.
    unsafe {
        mallopt(M_TRIM_THRESHOLD, 1 << 30);
        mallopt(M_MMAP_THRESHOLD, 32 << 20);
    }
}
