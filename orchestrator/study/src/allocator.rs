//! How a process that runs many simulations one after another keeps its memory flat.
//!
//! Each run allocates and frees big blocks, the plant's MuJoCo arena (13.6 MB for the crane)
//! and model, among small long-lived allocations. Three behaviours of glibc and the kernel
//! would make the peak resident memory of a sweep creep up with its number of runs:
//!
//! - glibc's mmap threshold is dynamic: after the first big block is freed, blocks of that
//!   size come from the heap instead of their own mapping, and the heap then spans holes
//!   between small live allocations;
//! - on a kernel whose transparent huge pages are `always`, those holes get filled back in,
//!   2 MB at a time, by page faults and by khugepaged collapsing a region with a single page in
//!   use, so the longer the sweep, the more of its heap is resident;
//! - freed small pages stay with the allocator (measured before the per-run trim: 24.6 MB
//!   after 3 000 crane runs against 15.1 MB after 100).
//!
//! [`prepare_for_many_runs`] fixes the threshold (every big block is its own mapping, returned
//! when freed) and turns huge pages off for the process; [`release_freed_memory`] after each
//! run hands freed pages back. Measured with the memory test's sweep (crane, debug build) on a
//! kernel set to THP `always`, defrag `never`, khugepaged scanning every second: 45.0 MB peak
//! at 1 000 runs and 50.3 MB at 10 000 before, 25.5 and 25.9 MB with both. With THP `madvise`
//! the sweep was flat already: 26.3 and 26.8 MB before, 25.4 and 25.6 MB with both.
//!
//! Neither changes what the program computes, only where the allocator puts memory.

/// Blocks of at least this size get their own mapping: above the biggest per-step buffers,
/// below the plant's arena and model.
const MMAP_THRESHOLD: libc::c_int = 256 * 1024;

/// Sets the process up for many runs (see the module documentation): glibc's mmap threshold
/// fixed at [`MMAP_THRESHOLD`], and no transparent huge pages. Both are process-wide; call it
/// once, before the first run.
pub fn prepare_for_many_runs() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets an allocator parameter; it takes no pointers. A refusal (0)
    // leaves the dynamic threshold, which costs memory, not correctness.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, MMAP_THRESHOLD);
    }
    #[cfg(target_os = "linux")]
    // SAFETY: PR_SET_THP_DISABLE takes integer arguments only. A kernel that refuses it (-1)
    // keeps its huge-page policy, which costs memory, not correctness.
    unsafe {
        libc::prctl(libc::PR_SET_THP_DISABLE, 1, 0, 0, 0);
    }
}

/// Hands the memory a finished run freed back to the system (see the module documentation).
pub fn release_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: malloc_trim only releases free memory of the allocator; it takes no pointers.
    unsafe {
        libc::malloc_trim(0);
    }
}

#[cfg(all(test, target_os = "linux", target_env = "gnu"))]
mod tests {
    use super::*;

    /// Where glibc puts a block: one of its own mappings starts on a page, after the chunk's
    /// 16-byte header; a block in the heap lies anywhere (at that offset once in 256).
    fn is_own_mapping(block: &[u8]) -> bool {
        block.as_ptr() as usize % 4096 == 16
    }

    #[test]
    fn after_a_big_block_is_freed_the_next_ones_still_get_their_own_mapping() {
        prepare_for_many_runs();
        // Freeing a mapped 4 MB block would raise glibc's dynamic threshold to 4 MB, and the
        // 512 kB block below would come from the heap.
        drop(std::hint::black_box(Vec::<u8>::with_capacity(4 << 20)));
        let block = std::hint::black_box(vec![1_u8; 512 << 10]);
        assert!(
            is_own_mapping(&block),
            "a 512 kB block at {:p} lies in the heap",
            block.as_ptr()
        );
    }
}
