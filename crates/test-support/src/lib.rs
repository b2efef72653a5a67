//! Helpers shared by the workspace's tests (a dev-dependency only, never published).
//!
//! [`CountingAllocator`] forwards every call to the system allocator and counts allocations
//! (`alloc`, `alloc_zeroed` and `realloc`; `dealloc` is not counted) three ways:
//!
//! - [`allocations`]: made by all threads since the program started;
//! - [`thread_allocations`]: made by the calling thread, so the test harness and concurrently
//!   running tests (which allocate on their own threads) cannot disturb a measurement;
//! - [`start_window`] / [`stop_window`]: made by all threads while a window is open.
//!
//! A test binary that measures allocations declares the allocator itself:
//!
//! ```
//! use tomp_test_support::CountingAllocator;
//!
//! #[global_allocator]
//! static GLOBAL: CountingAllocator = CountingAllocator;
//!
//! fn main() {
//!     let mut v = Vec::with_capacity(16);
//!     let before = tomp_test_support::thread_allocations();
//!     v.extend_from_slice(&[1.0_f64; 16]); // within capacity: no allocation
//!     assert_eq!(tomp_test_support::thread_allocations() - before, 0);
//!     v.push(2.0); // grows: one allocation
//!     assert_eq!(tomp_test_support::thread_allocations() - before, 1);
//! }
//! ```

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// A global allocator that forwards to [`System`] and counts allocations (see the crate docs).
pub struct CountingAllocator;

/// Allocations made by all threads.
static TOTAL: AtomicUsize = AtomicUsize::new(0);
/// Whether a window is open.
static WINDOW_OPEN: AtomicBool = AtomicBool::new(false);
/// Allocations made by all threads while a window was open.
static WINDOW: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// Allocations made by this thread (const-initialised, no destructor: usable in the allocator).
    static THREAD: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    TOTAL.fetch_add(1, Ordering::SeqCst);
    if WINDOW_OPEN.load(Ordering::Relaxed) {
        WINDOW.fetch_add(1, Ordering::Relaxed);
    }
    // `try_with` fails only while the thread is being torn down; nothing is measured then.
    let _ = THREAD.try_with(|c| c.set(c.get() + 1));
}

// SAFETY: forwards every call to the system allocator unchanged; only counts.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// Allocations made by all threads so far.
pub fn allocations() -> usize {
    TOTAL.load(Ordering::SeqCst)
}

/// Allocations made by the calling thread so far.
pub fn thread_allocations() -> usize {
    THREAD.with(|c| c.get())
}

/// Opens a window: from now on until [`stop_window`], allocations by all threads are counted
/// from zero.
pub fn start_window() {
    WINDOW.store(0, Ordering::SeqCst);
    WINDOW_OPEN.store(true, Ordering::SeqCst);
}

/// Closes the window opened by [`start_window`] and returns the allocations made while it was open.
pub fn stop_window() -> usize {
    WINDOW_OPEN.store(false, Ordering::SeqCst);
    WINDOW.load(Ordering::SeqCst)
}
