//! How the process heap treats the tensors a PPO update frees: kept for the next update
//! instead of handed back to the kernel.
//!
//! Every update allocates and frees the same few megabyte-sized candle buffers. glibc's
//! defaults map the larger ones fresh and trim freed memory back, so each update first-touches
//! its pages again: about 10% of a visual skill trainer's time went to those page faults.

/// Largest allocation glibc still serves from its heap rather than a fresh mapping: its own
/// ceiling (half a 64-bit heap), above any buffer a PPO update makes.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
const MMAP_THRESHOLD: i32 = 32 << 20;

/// Free memory at the top of a heap that glibc keeps before trimming it: 1 GiB, more than a
/// trainer's whole peak.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
const TRIM_THRESHOLD: i32 = 1 << 30;

/// Makes the heap keep freed memory for reuse (glibc on Linux; a no-op elsewhere). Returns
/// whether the allocator took the settings. Safe to call more than once.
pub fn keep_freed_memory() -> bool {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        // SAFETY: mallopt only sets allocator parameters; it takes plain integers.
        let mmap = unsafe { libc::mallopt(libc::M_MMAP_THRESHOLD, MMAP_THRESHOLD) };
        // SAFETY: as above.
        let trim = unsafe { libc::mallopt(libc::M_TRIM_THRESHOLD, TRIM_THRESHOLD) };
        mmap == 1 && trim == 1
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    {
        false
    }
}

#[cfg(all(test, target_os = "linux", target_env = "gnu"))]
mod tests {
    use super::*;

    /// Minor page faults of the calling thread so far.
    fn thread_faults() -> i64 {
        // SAFETY: getrusage fills the zeroed struct it is given.
        let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
        // SAFETY: as above; RUSAGE_THREAD counts this thread only.
        assert_eq!(
            unsafe { libc::getrusage(libc::RUSAGE_THREAD, &mut usage) },
            0
        );
        usage.ru_minflt
    }

    /// Allocates `bytes`, writes every page, frees it; returns the faults that took.
    fn touch_and_free(bytes: usize) -> i64 {
        let before = thread_faults();
        let mut buffer: Vec<u8> = Vec::with_capacity(bytes);
        for page in (0..bytes).step_by(4096) {
            buffer.spare_capacity_mut()[page].write(1);
        }
        std::hint::black_box(&buffer);
        drop(buffer);
        thread_faults() - before
    }

    #[test]
    fn the_allocator_takes_the_settings() {
        assert!(keep_freed_memory());
    }

    #[test]
    fn a_freed_update_sized_buffer_is_reused_without_faulting_again() {
        assert!(keep_freed_memory());
        let bytes = 24 << 20;
        let pages = (bytes / 4096) as i64;
        touch_and_free(bytes);
        let again = touch_and_free(bytes);
        assert!(
            again < pages / 20,
            "the second buffer should reuse the kept pages: {again} faults for {pages} pages"
        );
    }
}
