//! Runtime dispatch to code compiled for AVX2 (and FMA), written once for every kernel.
//!
//! Why no crate: `multiversion`, the maintained crate for this, clones one function body per
//! target and dispatches to the best clone. Six of the nine dispatched functions here run a
//! hand-written intrinsics kernel that has a separate portable body, which clones of one body do
//! not express, and five are methods, which it does not take since 0.7 (no `self`); its default
//! dispatcher also calls through a function pointer, where the `#[inline(always)]` callers here
//! inline the feature test and the call into their own (AVX2-compiled) loops.

/// Runs code compiled for the CPU features `[$feature, ...]` when the CPU has them.
///
/// * Expression form, the tail of a function: `cpu_dispatch!(["avx2"] => fast, portable)`
///   returns `unsafe { fast }` from the enclosing function when the CPU has every feature (and
///   `if cond`, when given, holds), else evaluates to `portable`. `fast` calls a function
///   compiled with `#[target_feature(enable = ...)]` for those features.
/// * Item form, in an `impl` block: `cpu_dispatch! { fn name / name_fast ["avx2", "fma"]
///   (&self, args) -> R => body }` defines `name`, which runs the method `body` compiled for the
///   features (through `name_fast`, defined too) when the CPU has them, else as compiled for the
///   baseline. `body` must be `#[inline(always)]`, so that each caller compiles it with its own
///   features; both run the same operations, so both give the same results (the compiler fuses
///   no multiply-add that the source does not ask for).
macro_rules! cpu_dispatch {
    ([$($feature:tt),+] $(if $cond:expr)? => $fast:expr, $portable:expr $(,)?) => {{
        #[cfg(target_arch = "x86_64")]
        if $(std::arch::is_x86_feature_detected!($feature))&&+ $(&& $cond)? {
            // SAFETY: the CPU has the features the function is compiled for (checked above).
            return unsafe { $fast };
        }
        $portable
    }};
    (
        $(#[$meta:meta])*
        $vis:vis fn $name:ident / $fast:ident [$($feature:tt),+]
        (&self $(, $arg:ident : $ty:ty)* $(,)?) $(-> $ret:ty)? => $body:ident
    ) => {
        $(#[$meta])*
        $vis fn $name(&self $(, $arg: $ty)*) $(-> $ret)? {
            $crate::dispatch::cpu_dispatch!(
                [$($feature),+] => self.$fast($($arg),*),
                self.$body($($arg),*)
            )
        }

        #[cfg(target_arch = "x86_64")]
        #[target_feature($(enable = $feature),+)]
        unsafe fn $fast(&self $(, $arg: $ty)*) $(-> $ret)? {
            self.$body($($arg),*)
        }
    };
}

pub(crate) use cpu_dispatch;
