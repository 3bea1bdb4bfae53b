//! Heap figures for the large-mesh benchmarks (issue 7): on wasm32 the global allocator is the
//! system one (dlmalloc) wrapped with two counters, the bytes live now and the most live since the
//! last `reset_peak`, plus the linear memory's size (it only grows: its size after a stage is the
//! high-water mark of everything before). Natively nothing is wrapped (the benches read VmHWM) and
//! the figures are zero.
//!
//! Cost: two relaxed atomic updates per allocation (wasm32 without threads lowers them to plain
//! loads and stores); the transfer benchmark did not move measurably.

/// What `memory_stats` returns, in bytes.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct MemoryStats {
    /// Bytes allocated and not yet freed.
    pub live_bytes: u64,
    /// The most `live_bytes` since the last `reset_peak` (or the start).
    pub peak_bytes: u64,
    /// The size of the wasm linear memory (pages x 64 KiB).
    pub linear_memory_bytes: u64,
}

#[cfg(target_arch = "wasm32")]
mod counting {
    use std::alloc::{GlobalAlloc, Layout, System};
    use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};

    pub static LIVE: AtomicUsize = AtomicUsize::new(0);
    pub static PEAK: AtomicUsize = AtomicUsize::new(0);

    pub struct Counting;

    fn grew(bytes: usize) {
        let live = LIVE.fetch_add(bytes, Relaxed) + bytes;
        if live > PEAK.load(Relaxed) {
            PEAK.store(live, Relaxed);
        }
    }

    // SAFETY: every call forwards to `System` with the caller's layout; the counters only observe.
    unsafe impl GlobalAlloc for Counting {
        unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
            let p = System.alloc(layout);
            if !p.is_null() {
                grew(layout.size());
            }
            p
        }
        unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
            let p = System.alloc_zeroed(layout);
            if !p.is_null() {
                grew(layout.size());
            }
            p
        }
        unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
            System.dealloc(ptr, layout);
            LIVE.fetch_sub(layout.size(), Relaxed);
        }
        unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
            let p = System.realloc(ptr, layout, new_size);
            if !p.is_null() {
                LIVE.fetch_sub(layout.size(), Relaxed);
                grew(new_size);
            }
            p
        }
    }

    #[global_allocator]
    static GLOBAL: Counting = Counting;
}

/// The heap's figures now.
pub fn memory_stats() -> MemoryStats {
    #[cfg(target_arch = "wasm32")]
    {
        use std::sync::atomic::Ordering::Relaxed;
        MemoryStats {
            live_bytes: counting::LIVE.load(Relaxed) as u64,
            peak_bytes: counting::PEAK.load(Relaxed) as u64,
            linear_memory_bytes: (core::arch::wasm32::memory_size(0) as u64) * 65_536,
        }
    }
    #[cfg(not(target_arch = "wasm32"))]
    MemoryStats::default()
}

/// Starts a new peak at the bytes live now.
pub fn reset_peak() {
    #[cfg(target_arch = "wasm32")]
    {
        use std::sync::atomic::Ordering::Relaxed;
        counting::PEAK.store(counting::LIVE.load(Relaxed), Relaxed);
    }
}
