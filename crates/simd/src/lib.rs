//! # tomp-simd: runtime dispatch to code compiled for AVX2 (and FMA)
//!
//! The tomp crates build for baseline x86-64 (SSE2). Each numerical kernel that gains from AVX2
//! (and FMA) has a copy compiled with `#[target_feature(enable = ...)]`, and [`cpu_dispatch!`]
//! runs that copy when the CPU has the features, the portable code otherwise. The feature test is
//! the standard library's `is_x86_feature_detected!` (a cached atomic load after the first call:
//! no allocation, no lock). Every crate of the workspace that dispatches uses this one macro.
//!
//! Why no external crate: `multiversion` (the maintained crate for this) clones one function
//! body per target and dispatches to the best clone. Several kernels here are hand-written
//! intrinsics with a separate portable body (the AVX2 Hermite interpolation, most of dmp3's
//! kernels), which clones of one body do not express; several dispatched functions are methods,
//! which it does not take (no `self`); its default dispatcher calls through a function
//! pointer, where the `#[inline(always)]` callers here inline the feature test and the call into
//! their own loops; and it brings a proc-macro (syn) build into every crate for what is a
//! forty-line `macro_rules!`.
//!
//! Both copies of a kernel run the same operations, so both give the same numbers: Rust fuses no
//! multiply-add that the source does not ask for (`mul_add`), and a kernel compiled with `fma`
//! only uses it where its source calls `mul_add`, which the portable body computes exactly too.
#![deny(missing_docs)]
#![no_std]

/// Runs code compiled for the CPU features `[$feature, ...]` when the CPU has them.
///
/// * Expression form, the tail of a function: `cpu_dispatch!(["avx2"] => fast, portable)`
///   returns `unsafe { fast }` from the enclosing function when the CPU has every feature (and
///   `if cond`, when given, holds), else evaluates to `portable`. `fast` calls a function
///   compiled with `#[target_feature(enable = ...)]` for those features (and only on
///   `x86_64`: elsewhere the macro is `portable`).
/// * Item form, in an `impl` block: `cpu_dispatch! { fn name / name_fast ["avx2", "fma"]
///   (&self, args) -> R => body }` defines `name`, which runs the method `body` compiled for the
///   features (through `name_fast`, defined too) when the CPU has them, else as compiled for the
///   baseline. `body` must be `#[inline(always)]`, so that each caller compiles it with its own
///   features; both run the same operations, so both give the same results.
///
/// ```
/// use tomp_simd::cpu_dispatch;
///
/// fn sum(v: &[f64]) -> f64 {
///     cpu_dispatch!(["avx2"] => sum_avx2(v), sum_body(v))
/// }
///
/// #[cfg(target_arch = "x86_64")]
/// #[target_feature(enable = "avx2")]
/// fn sum_avx2(v: &[f64]) -> f64 {
///     sum_body(v)
/// }
///
/// #[inline(always)]
/// fn sum_body(v: &[f64]) -> f64 {
///     v.iter().sum()
/// }
///
/// struct Scaled(f64);
///
/// impl Scaled {
///     cpu_dispatch! {
///         /// `x` times the factor.
///         fn apply / apply_avx2 ["avx2", "fma"] (&self, x: f64) -> f64 => apply_body
///     }
///
///     #[inline(always)]
///     fn apply_body(&self, x: f64) -> f64 {
///         self.0 * x
///     }
/// }
///
/// assert_eq!(sum(&[1.0, 2.0, 3.0]), 6.0);
/// assert_eq!(Scaled(2.0).apply(1.5), 3.0);
/// ```
#[macro_export]
macro_rules! cpu_dispatch {
    ([$($feature:tt),+] $(if $cond:expr)? => $fast:expr, $portable:expr $(,)?) => {{
        #[cfg(target_arch = "x86_64")]
        if $(::std::arch::is_x86_feature_detected!($feature))&&+ $(&& $cond)? {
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
            $crate::cpu_dispatch!(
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
