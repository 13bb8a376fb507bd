//! The Rust functions compiled code calls: every operation that is not one instruction, each
//! the interpreter's own code (`vm::un`, `vm::bin`, the atmosphere, the root finders,
//! interpolation), so both engines compute the same bits.

use super::{Ctx, Func};
use crate::vm::{self, Bin, Lane, Un, LANES};

/// The context's atmospheres and tables.
///
/// # Safety
/// `ctx` is the one [`Func::run`] made, alive for the call.
unsafe fn parts<'a>(ctx: *const Ctx) -> (&'a vm::Tables, &'a [crate::atmosphere::Atmosphere], &'a Func) {
    let ctx = unsafe { &*ctx };
    unsafe { (&*ctx.tables, std::slice::from_raw_parts(ctx.atmospheres, ctx.n_atmospheres), &*ctx.func) }
}

/// Runs `f`; a panic in it is parked in the context (see [`Ctx::panic`]) and `fallback`
/// returned, since unwinding through compiled frames is undefined.
fn guarded<R>(ctx: *const Ctx, fallback: R, f: impl FnOnce() -> R) -> R {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(v) => v,
        Err(p) => {
            // SAFETY: `ctx` is the live context of the running `Func::run`.
            let ctx = unsafe { &*ctx };
            // Keep the first: a later one may be its consequence.
            let first = ctx.panic.take().unwrap_or(p);
            ctx.panic.set(Some(first));
            fallback
        }
    }
}

macro_rules! unary {
    ($($v:ident),* $(,)?) => {
        /// The address of `extern "C" fn(f64) -> f64` computing `vm::un(f, x)`.
        pub fn un_scalar(f: Un) -> usize {
            match f {
                $(Un::$v => {
                    extern "C" fn g(x: f64) -> f64 {
                        vm::un(Un::$v, x)
                    }
                    g as *const () as usize
                })*
            }
        }
        /// The address of `extern "C" fn(slots, d, a)` computing `vm::un(f, _)` lane by lane.
        pub fn un_lanes(f: Un) -> usize {
            match f {
                $(Un::$v => {
                    /// # Safety
                    /// `d` and `a` are in bounds of the slots at `s`.
                    unsafe extern "C" fn g(s: *mut Lane, d: u32, a: u32) {
                        let x = unsafe { *s.add(a as usize) };
                        let r: Lane = std::array::from_fn(|l| vm::un(Un::$v, x[l]));
                        unsafe { *s.add(d as usize) = r };
                    }
                    g as *const () as usize
                })*
            }
        }
    };
}

unary!(
    Neg, Abs, Sqrt, Cbrt, Sin, Cos, Tan, Asin, Acos, Atan, Exp, Ln, Log10, Floor, Ceil, Round, Sign, Sind, Cosd, Tand, Atand, Sinh, Cosh,
    Tanh, Not, IsNan,
);

macro_rules! binary {
    ($($v:ident),* $(,)?) => {
        /// The address of `extern "C" fn(f64, f64) -> f64` computing `vm::bin(f, x, y)`.
        pub fn bin_scalar(f: Bin) -> usize {
            match f {
                $(Bin::$v => {
                    extern "C" fn g(x: f64, y: f64) -> f64 {
                        vm::bin(Bin::$v, x, y)
                    }
                    g as *const () as usize
                })*
            }
        }
        /// The address of `extern "C" fn(slots, d, a, b)` computing `vm::bin(f, _, _)` lane
        /// by lane.
        pub fn bin_lanes(f: Bin) -> usize {
            match f {
                $(Bin::$v => {
                    /// # Safety
                    /// `d`, `a` and `b` are in bounds of the slots at `s`.
                    unsafe extern "C" fn g(s: *mut Lane, d: u32, a: u32, b: u32) {
                        let (x, y) = unsafe { (*s.add(a as usize), *s.add(b as usize)) };
                        let r: Lane = std::array::from_fn(|l| vm::bin(Bin::$v, x[l], y[l]));
                        unsafe { *s.add(d as usize) = r };
                    }
                    g as *const () as usize
                })*
            }
        }
    };
}

binary!(Add, Sub, Mul, Div, Pow, Min, Max, Atan2, Hypot, Lt, Le, Gt, Ge, Eq, Ne, And, Or);

/// # Safety
/// As [`parts`]; `which` is (atmosphere << 16) | quantity of a real atmosphere.
pub unsafe extern "C" fn atmo_scalar(ctx: *const Ctx, which: u32, h: f64) -> f64 {
    guarded(ctx, f64::NAN, || {
        let (_, atm, _) = unsafe { parts(ctx) };
        atm[(which >> 16) as usize].eval((which & 0xffff) as usize, h)
    })
}

/// # Safety
/// As [`atmo_scalar`]; `d` and `h` are in bounds of the slots at `s`.
pub unsafe extern "C" fn atmo_lanes(ctx: *const Ctx, which: u32, s: *mut Lane, d: u32, h: u32) {
    guarded(ctx, (), || {
        let (_, atm, _) = unsafe { parts(ctx) };
        let a = &atm[(which >> 16) as usize];
        let x = unsafe { *s.add(h as usize) };
        let r: Lane = std::array::from_fn(|l| a.eval((which & 0xffff) as usize, x[l]));
        unsafe { *s.add(d as usize) = r };
    })
}

/// Solve `i` to its root with its compiled body, the result in slot `d`.
///
/// # Safety
/// As [`Func::run`]: the slots at `s` cover the solve and its body.
pub unsafe extern "C" fn solve_scalar(ctx: *const Ctx, i: u32, s: *mut f64, d: u32) {
    guarded(ctx, (), || {
        let (t, _, func) = unsafe { parts(ctx) };
        let sv = &t.solves[i as usize];
        let v = unsafe { vm::run_solve_with(sv, s, || func.run_body(i, s.cast(), ctx)) };
        unsafe { *s.add(d as usize) = v };
    })
}

/// [`solve_scalar`] over lanes.
///
/// # Safety
/// As [`solve_scalar`].
pub unsafe extern "C" fn solve_lanes(ctx: *const Ctx, i: u32, s: *mut Lane, d: u32) {
    guarded(ctx, (), || {
        let (t, _, func) = unsafe { parts(ctx) };
        let sv = &t.solves[i as usize];
        let v = unsafe { vm::run_solve_lanes_with(sv, s, || func.run_body(i, s.cast(), ctx)) };
        unsafe { *s.add(d as usize) = v };
    })
}

/// The segment(s) `cell` holds when it was found for `key` (axis address, point bits),
/// else `find`'s, remembered.
fn remembered<K: Copy + PartialEq, V: Copy>(cell: &std::cell::Cell<(usize, K, V)>, key: (usize, K), find: impl FnOnce() -> V) -> V {
    match cell.get() {
        (a, b, v) if (a, b) == key => v,
        _ => {
            let v = find();
            cell.set((key.0, key.1, v));
            v
        }
    }
}

/// Interpolation `i`, the result in slot `d` (its status slots set as the interpreter sets
/// them), reusing the context's last segment when it was of the same axis at the same point.
///
/// # Safety
/// As [`solve_scalar`].
pub unsafe extern "C" fn interp_scalar(ctx: *const Ctx, i: u32, s: *mut f64, d: u32) {
    guarded(ctx, (), || {
        let (t, _, _) = unsafe { parts(ctx) };
        let cx = unsafe { &*ctx };
        let ip = &t.interps[i as usize];
        let get = |k: u32| unsafe { *s.add(k as usize) };
        let (x, y) = (get(ip.x), ip.y.map_or(0.0, get));
        let key = (ip.xs.as_ptr() as usize, x.to_bits());
        let sx = remembered(&cx.search, key, || ip.segment(x));
        let (v, status, info) = ip.eval_found(x, y, sx);
        unsafe {
            *s.add(ip.status as usize) = status;
            *s.add(ip.info as usize) = info;
            *s.add(d as usize) = v;
        }
    })
}

/// [`interp_scalar`] over lanes.
///
/// # Safety
/// As [`solve_scalar`].
pub unsafe extern "C" fn interp_lanes(ctx: *const Ctx, i: u32, s: *mut Lane, d: u32) {
    guarded(ctx, (), || {
        let (t, _, _) = unsafe { parts(ctx) };
        let cx = unsafe { &*ctx };
        let ip = &t.interps[i as usize];
        let get = |k: u32| unsafe { *s.add(k as usize) };
        let (x, y) = (get(ip.x), ip.y.map_or([0.0; LANES], get));
        let key = (ip.xs.as_ptr() as usize, x.map(f64::to_bits));
        let sx = remembered(&cx.search_lanes, key, || ip.segments(&x));
        let (v, status, info) = ip.eval_lanes_found(&x, &y, &sx);
        unsafe {
            *s.add(ip.status as usize) = status;
            *s.add(ip.info as usize) = info;
            *s.add(d as usize) = v;
        }
    })
}

const _: () = assert!(LANES == 8, "emit.rs splits a lane into four two-wide vectors");
