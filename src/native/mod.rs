//! The native engine: a [`Code`]'s register ops compiled to machine code with Cranelift the
//! first time the code runs, one function per list (and per solve body it reaches).
//!
//! The interpreter (`vm.rs`) stays the reference: the native code performs the same IEEE
//! operations on the same operands in the same order, and calls the very Rust functions the
//! interpreter calls for everything that is not one instruction (`vm::un`, `vm::bin`, the
//! atmosphere, the root finders, interpolation), so the two agree bit for bit
//! (`tests/engines.rs` runs random programs through both). What it saves is the dispatch of
//! every op and the reload of every operand: values stay in registers from op to op, and the
//! lanes of a batch run as two-wide vectors.
//!
//! A code list is compiled in chunks of at most [`CHUNK`] ops (a function each), so compile
//! time stays linear in the program's size. If Cranelift cannot compile a list, the list
//! keeps running interpreted.

mod calls;
mod emit;
mod liveness;
mod step_loop;

use std::collections::{BTreeSet, HashSet};
use std::sync::{Arc, Mutex, OnceLock};

use cranelift_codegen::isa::OwnedTargetIsa;
use cranelift_codegen::settings::{self, Configurable};
use cranelift_jit::{JITBuilder, JITModule};

use crate::atmosphere::Atmosphere;
use crate::vm::{Lane, Op, Tables};

/// Ops per compiled function: large enough that calls between chunks cost nothing, small
/// enough that register allocation (superlinear in a function's size) stays fast.
pub const CHUNK: usize = 1500;

/// How slots are laid out: one `f64` per slot, or one [`Lane`] per slot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shape {
    Scalar,
    Lanes,
}

type Entry = unsafe extern "C" fn(*mut u8, *const Ctx);

/// A step loop (`step_loop.rs`): slots, context, steps, h, accumulators; the steps taken.
type LoopEntry = unsafe extern "C" fn(*mut u8, *const Ctx, u64, f64, *mut u8) -> u64;

/// Compiled code for one shape: the chunks of the list in order, and the bodies of the solves
/// it reaches by solve index.
pub struct Func {
    chunks: Vec<Entry>,
    /// For a step loop, the loop (and `chunks` is empty).
    looped: Option<LoopEntry>,
    bodies: Vec<Option<Vec<Entry>>>,
    /// Owns the machine code the pointers above point into.
    _memory: Memory,
}

/// What compiled code reads besides its slots: passed by pointer to every helper call.
#[repr(C)]
pub struct Ctx {
    atmospheres: *const Atmosphere,
    n_atmospheres: usize,
    tables: *const Tables,
    func: *const Func,
    /// A panic a helper caught (it cannot unwind through compiled frames), resumed by
    /// [`Func::run`] once the compiled function has returned.
    panic: std::cell::Cell<Option<Box<dyn std::any::Any + Send>>>,
    /// The last search of an interpolation: a section's lift and drag (and the same look-up
    /// written twice in a model) search one table's axis at one angle. Keyed by the axis'
    /// address (the tables do not change while the code runs) and the point's bits.
    search: std::cell::Cell<(usize, u64, crate::vm::Segment)>,
    search_lanes: std::cell::Cell<(usize, [u64; crate::vm::LANES], [crate::vm::Segment; crate::vm::LANES])>,
}

impl Ctx {
    fn new(atmospheres: &[Atmosphere], tables: &Tables, func: &Func) -> Ctx {
        Ctx {
            atmospheres: atmospheres.as_ptr(),
            n_atmospheres: atmospheres.len(),
            tables,
            func,
            panic: Default::default(),
            search: std::cell::Cell::new((0, 0, Err(0.0))),
            search_lanes: std::cell::Cell::new((0, [0; crate::vm::LANES], [Err(0.0); crate::vm::LANES])),
        }
    }
}

impl Func {
    /// Runs the compiled list over slots at `s`.
    ///
    /// # Safety
    /// `s` covers every slot the list (and the solve bodies it reaches) touches, laid out as
    /// this function's shape, and `tables`/`atmospheres` are the ones the code was compiled
    /// against.
    pub unsafe fn run(&self, s: *mut u8, tables: &Tables, atmospheres: &[Atmosphere]) {
        let ctx = Ctx::new(atmospheres, tables, self);
        for f in &self.chunks {
            unsafe { f(s, &ctx) };
            // A panic cannot unwind through compiled frames: a helper catches it, parks it
            // and returns; it goes on from here, as the interpreter's would.
            if let Some(p) = ctx.panic.take() {
                std::panic::resume_unwind(p);
            }
        }
    }

    /// Runs the compiled step loop: up to `n` steps of `h` (`crate::steps`).
    ///
    /// # Safety
    /// As [`Func::run`], and `acc` holds the loop's accumulators in `s`'s layout.
    pub unsafe fn run_steps(
        &self,
        s: *mut u8,
        acc: *mut u8,
        n: u64,
        h: f64,
        tables: &Tables,
        atmospheres: &[Atmosphere],
    ) -> crate::steps::Taken {
        let f = self.looped.expect("a step loop");
        let ctx = Ctx::new(atmospheres, tables, self);
        let steps = unsafe { f(s, &ctx, n, h, acc) };
        if let Some(p) = ctx.panic.take() {
            std::panic::resume_unwind(p);
        }
        crate::steps::Taken { steps, stopped: steps < n }
    }

    /// Runs solve `i`'s compiled body (every solve the list reaches has one: `compile`).
    ///
    /// # Safety
    /// As [`Func::run`].
    unsafe fn run_body(&self, i: u32, s: *mut u8, ctx: *const Ctx) {
        let chunks = self.bodies[i as usize].as_ref().expect("a compiled body for every solve reached");
        for f in chunks {
            unsafe { f(s, ctx) };
        }
    }
}

/// The JIT's memory, freed when the last code compiled in it is dropped.
struct Memory(Option<JITModule>);

// SAFETY: the module is never used after `finalize_definitions`; it only holds the executable
// memory (read-only from then on) until it is dropped, which happens once, by its owner.
unsafe impl Send for Memory {}
unsafe impl Sync for Memory {}

impl Drop for Memory {
    fn drop(&mut self) {
        if let Some(m) = self.0.take() {
            // SAFETY: the `Func` that owns this memory is being dropped, and with it every
            // pointer into the code.
            unsafe { m.free_memory() };
        }
    }
}

/// The host's instruction set, detected once.
fn isa() -> Option<&'static OwnedTargetIsa> {
    static ISA: OnceLock<Option<OwnedTargetIsa>> = OnceLock::new();
    ISA.get_or_init(|| {
        let mut flags = settings::builder();
        flags.set("opt_level", "speed").ok()?;
        flags.set("is_pic", "false").ok()?;
        flags.set("enable_verifier", if cfg!(debug_assertions) { "true" } else { "false" }).ok()?;
        cranelift_native::builder().ok()?.finish(settings::Flags::new(flags)).ok()
    })
    .as_ref()
}

/// Compiles `ops` (and every solve body they reach) for `shape`; None when this host has no
/// Cranelift backend or compilation fails, and the code then runs interpreted.
pub fn compile(ops: &[Op], tables: &Tables, shape: Shape, outside: Option<&HashSet<u32>>) -> Option<Func> {
    compile_with(ops, tables, shape, |unit| unit.list(ops, tables, outside).map(|c| (c, None)))
}

/// Compiles `ops` as one step loop with `spec`'s work after each step (`step_loop.rs`).
pub fn compile_steps(
    ops: &[Op],
    tables: &Tables,
    shape: Shape,
    spec: &crate::steps::StepSpec,
    outside: Option<&HashSet<u32>>,
) -> Option<Func> {
    compile_with(ops, tables, shape, |unit| unit.step_loop(ops, tables, spec, outside).map(|id| (Vec::new(), Some(id))))
}

/// Compiles what `main` declares (chunks, or a loop), then the body of every solve `ops`
/// reach.
fn compile_with(
    ops: &[Op],
    tables: &Tables,
    shape: Shape,
    main: impl FnOnce(&mut emit::Unit) -> Option<(Vec<cranelift_module::FuncId>, Option<cranelift_module::FuncId>)>,
) -> Option<Func> {
    let isa = isa()?.clone();
    // Owned by `Memory` from the start, so a compile that fails frees what it allocated.
    let mut memory = Memory(Some(JITModule::new(JITBuilder::with_isa(isa, cranelift_module::default_libcall_names()))));
    let module = memory.0.as_mut().expect("just made");
    let mut unit = emit::Unit::new(module, shape);
    let (chunks, looped) = main(&mut unit)?;
    let mut bodies = vec![None; tables.solves.len()];
    for i in reached_solves(ops, tables) {
        let sv = &tables.solves[i as usize];
        let body = match shape {
            Shape::Scalar => &sv.body,
            Shape::Lanes => &sv.lane_body,
        };
        // Outside its body, a solve's slots are read by the root finder only (the residual and
        // Newton's derivative): the code after the solve reads its result, which the
        // helper writes. Every other result of the body is a temporary.
        let read_by_finder: HashSet<u32> = [Some(sv.residual), newton_derivative(sv)].into_iter().flatten().collect();
        bodies[i as usize] = Some(unit.list(body, tables, Some(&read_by_finder))?);
    }
    drop(unit);
    module.finalize_definitions().ok()?;
    let resolve = |ids: &Vec<cranelift_module::FuncId>| -> Vec<Entry> {
        ids.iter()
            .map(|&id| {
                // SAFETY: every function was declared with the `Entry` signature (emit.rs).
                unsafe { std::mem::transmute::<*const u8, Entry>(module.get_finalized_function(id)) }
            })
            .collect()
    };
    let chunks = resolve(&chunks);
    let looped = looped.map(|id| {
        // SAFETY: the loop was declared with the `LoopEntry` signature (step_loop.rs).
        unsafe { std::mem::transmute::<*const u8, LoopEntry>(module.get_finalized_function(id)) }
    });
    let bodies = bodies.iter().map(|b| b.as_ref().map(resolve)).collect();
    Some(Func { chunks, looped, bodies, _memory: memory })
}

fn newton_derivative(sv: &crate::vm::Solve) -> Option<u32> {
    match sv.method {
        crate::vm::Method::Newton { deriv, .. } => Some(deriv),
        crate::vm::Method::Bracket { .. } => None,
    }
}

/// The solves `ops` run, directly or inside the bodies of other solves.
fn reached_solves(ops: &[Op], tables: &Tables) -> BTreeSet<u32> {
    let mut seen = BTreeSet::new();
    let mut todo: Vec<&[Op]> = vec![ops];
    while let Some(list) = todo.pop() {
        for op in list {
            if let Op::Solve(i, _) = *op {
                if seen.insert(i) {
                    let sv = &tables.solves[i as usize];
                    todo.push(&sv.body);
                    todo.push(&sv.lane_body);
                }
            }
        }
    }
    seen
}

/// A compiled step loop (None: it could not be compiled) for a shape and a spec.
type StepLoop = (Shape, crate::steps::StepSpec, Option<Arc<Func>>);

/// Lazily compiled native code of one [`Code`](crate::vm::Code), shared by its clones.
#[derive(Default)]
pub struct Cache {
    scalar: OnceLock<Option<Func>>,
    lanes: OnceLock<Option<Func>>,
    /// Step loops, by shape and spec (a program has a few: with and without stops).
    loops: Mutex<Vec<StepLoop>>,
}

impl Cache {
    /// The compiled code for `shape`, compiling it on first use.
    pub fn get(&self, shape: Shape, ops: &[Op], tables: &Tables, outside: Option<&HashSet<u32>>) -> Option<&Func> {
        let cell = match shape {
            Shape::Scalar => &self.scalar,
            Shape::Lanes => &self.lanes,
        };
        cell.get_or_init(|| if ops.is_empty() { None } else { compile(ops, tables, shape, outside) }).as_ref()
    }
}

impl Cache {
    /// The compiled step loop for `shape` and `spec`, compiling it on first use.
    pub fn steps(
        &self,
        shape: Shape,
        spec: &crate::steps::StepSpec,
        ops: &[Op],
        tables: &Tables,
        outside: Option<&HashSet<u32>>,
    ) -> Option<Arc<Func>> {
        // Asked once per leg, not per step; a poisoned lock only means another thread's
        // compile panicked, and the list is still whole.
        let mut loops = self.loops.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((_, _, f)) = loops.iter().find(|(sh, sp, _)| *sh == shape && sp == spec) {
            return f.clone();
        }
        let f = if ops.is_empty() { None } else { compile_steps(ops, tables, shape, spec, outside).map(Arc::new) };
        loops.push((shape, spec.clone(), f.clone()));
        f
    }
}

impl std::fmt::Debug for Cache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("native::Cache")
    }
}

/// Slots as bytes, for the compiled functions.
pub fn bytes(slots: &mut [f64]) -> *mut u8 {
    slots.as_mut_ptr().cast()
}

/// Lanes as bytes.
pub fn lane_bytes(slots: &mut [Lane]) -> *mut u8 {
    slots.as_mut_ptr().cast()
}
