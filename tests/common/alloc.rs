//! A global allocator that forwards to the system allocator and reports the size of every
//! allocation and reallocation to a test's own recording function.

use std::alloc::{GlobalAlloc, Layout, System};

/// `#[global_allocator] static A: Recording = Recording(record);` with `record(size)` deciding
/// what to count (it must not allocate).
pub struct Recording(pub fn(usize));

// SAFETY: every call is forwarded unchanged to `System`; the recording function only observes
// the size.
unsafe impl GlobalAlloc for Recording {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        (self.0)(layout.size());
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System.alloc` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        (self.0)(new_size);
        // SAFETY: as for `alloc`/`dealloc`.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}
