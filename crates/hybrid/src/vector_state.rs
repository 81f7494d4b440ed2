//! Housekeeping after wide-vector (AVX, AVX-512) code.
//!
//! Linear-algebra kernels chosen at run time for the CPU (faer's, through `pulp`) can return
//! with the upper halves of the vector registers still in use. Code compiled for the baseline
//! x86-64 target, as this workspace is (SSE encodings), then pays a penalty on every vector
//! instruction until that state is cleared. Measured on this project's machine (Intel Xeon with
//! AVX-512): one 42x42 eigen-decomposition before the baseline CVODE run made the run 50 %
//! slower (9.8 to 14.9 ms) and an RK4 run twice as slow, with identical results; after
//! `vzeroupper` the runs took their usual time. [`clear_upper_vector_state`] issues it; the
//! drivers call it at the start of every run and the core after its dense decompositions.

/// Clear the upper halves of the vector registers (`vzeroupper`) when the CPU has AVX;
/// nothing on other CPUs or architectures. Costs a few cycles.
pub fn clear_upper_vector_state() {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx")]
        unsafe fn zero_upper() {
            std::arch::x86_64::_mm256_zeroupper()
        }
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU supports AVX (checked just above).
            unsafe { zero_upper() }
        }
    }
}
