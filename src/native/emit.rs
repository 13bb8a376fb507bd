//! Register ops to Cranelift IR, one straight-line function per chunk of a list.
//!
//! Every op still stores its result in its slot (other lists, the step loop and the outputs
//! read slots), but a value read again in the same function comes from the SSA value that
//! computed it, not from memory. Operations that are one IEEE instruction (+ - * / sqrt, neg,
//! abs, comparisons, selects, the NaN-propagating min and max) are emitted inline; every
//! other function calls the Rust function the interpreter calls (`calls.rs`), so results
//! agree bit for bit.

use std::collections::{HashMap, HashSet};

use cranelift_codegen::ir::condcodes::FloatCC;
use cranelift_codegen::ir::{types, AbiParam, Endianness, InstBuilder, MemFlags, SigRef, Signature, Type, Value};
use cranelift_frontend::{FunctionBuilder, FunctionBuilderContext};
use cranelift_jit::JITModule;
use cranelift_module::{FuncId, Linkage, Module};

use super::{calls, liveness, Shape, CHUNK};
use crate::vm::{Bin, Op, Tables, Un};

/// The functions of one [`super::compile`]: chunks of lists, all in one module.
pub struct Unit<'m> {
    module: &'m mut JITModule,
    shape: Shape,
    fbc: FunctionBuilderContext,
    count: usize,
}

impl<'m> Unit<'m> {
    pub fn new(module: &'m mut JITModule, shape: Shape) -> Self {
        Unit { module, shape, fbc: FunctionBuilderContext::new(), count: 0 }
    }

    /// Compiles `ops` as functions of [`CHUNK`] ops each. With `outside`, the slots read
    /// outside the list, results that only the same function reads are not stored.
    pub fn list(&mut self, ops: &[Op], tables: &Tables, outside: Option<&HashSet<u32>>) -> Option<Vec<FuncId>> {
        // A list whose first op reads the register has no register to read (`Code` refuses
        // one; a hand-built solve body might be one): leave it to the interpreter.
        if ops.first().is_some_and(crate::vm::reads_register) {
            return None;
        }
        let elide = outside.map(|o| liveness::temporaries(ops, tables, self.shape, o)).unwrap_or_default();
        let dead = outside.map_or_else(|| vec![false; ops.len()], |o| liveness::dead(ops, tables, o));
        let mut ids = Vec::new();
        for (k, (chunk, dead)) in ops.chunks(CHUNK).zip(dead.chunks(CHUNK)).enumerate() {
            // A register form at a chunk's start reads the slot the op before it wrote.
            let prev = (k > 0).then(|| ops[k * CHUNK - 1].dst());
            ids.push(self.function(chunk, dead, prev, tables, &elide)?);
        }
        Some(ids)
    }

    fn function(&mut self, ops: &[Op], dead: &[bool], prev: Option<u32>, tables: &Tables, elide: &HashSet<u32>) -> Option<FuncId> {
        let shape = self.shape;
        self.define(&[], None, |b, params, ptr| {
            let (s, cx) = (params[0], params[1]);
            let written: HashSet<u32> = ops.iter().flat_map(|op| liveness::clobbers(op, tables)).collect();
            let mut e = Emitter::new(b, shape, s, cx, ptr, elide, written);
            e.ops(ops, dead, prev, tables);
            b.ins().return_(&[]);
        })
    }

    /// Declares and compiles a function of (slots, context, `params`...) returning `ret`,
    /// whose entry block `body` fills (given the entry's parameters and the pointer type).
    pub(super) fn define(
        &mut self,
        params: &[Type],
        ret: Option<Type>,
        body: impl FnOnce(&mut FunctionBuilder, &[Value], Type),
    ) -> Option<FuncId> {
        let ptr = self.module.target_config().pointer_type();
        let mut ctx = self.module.make_context();
        ctx.func.signature.params.push(AbiParam::new(ptr));
        ctx.func.signature.params.push(AbiParam::new(ptr));
        ctx.func.signature.params.extend(params.iter().map(|&t| AbiParam::new(t)));
        ctx.func.signature.returns.extend(ret.map(AbiParam::new));
        let sig = ctx.func.signature.clone();
        {
            let mut b = FunctionBuilder::new(&mut ctx.func, &mut self.fbc);
            let block = b.create_block();
            b.append_block_params_for_function_params(block);
            b.switch_to_block(block);
            let params = b.block_params(block).to_vec();
            body(&mut b, &params, ptr);
            b.seal_all_blocks();
            b.finalize();
        }
        let name = format!("rdaa{}", self.count);
        self.count += 1;
        let id = self.module.declare_function(&name, Linkage::Local, &sig).ok()?;
        // `RDAA_NATIVE_DUMP=1` prints the machine code of every function compiled (to read
        // what the compiler made of a model; not a user feature).
        ctx.set_disasm(std::env::var_os("RDAA_NATIVE_DUMP").is_some());
        let ok = self.module.define_function(id, &mut ctx).is_ok();
        if let Some(code) = ctx.compiled_code().and_then(|c| c.vcode.as_ref()) {
            eprintln!("{code}");
        }
        self.module.clear_context(&mut ctx);
        ok.then_some(id)
    }

    pub(super) fn shape(&self) -> Shape {
        self.shape
    }
}

/// The unary functions emitted as instructions; the others call `vm::un`. In lanes a call
/// reads its operand from the slot vector, which `liveness` must know: one decision, here.
pub fn un_inline(f: Un) -> bool {
    matches!(f, Un::Neg | Un::Abs | Un::Sqrt | Un::Not | Un::IsNan)
}

/// The binary functions emitted as instructions; the others call `vm::bin`.
pub fn bin_inline(f: Bin) -> bool {
    !matches!(f, Bin::Pow | Bin::Atan2 | Bin::Hypot)
}

/// A slot's value: one f64, or the four two-wide vectors of a lane.
pub(super) type Val = Vec<Value>;

/// The comparison of each lane: an i8 for a scalar, a lane mask for vectors.
pub(super) type Mask = Vec<Value>;

pub(super) struct Emitter<'a, 'b> {
    pub(super) b: &'a mut FunctionBuilder<'b>,
    shape: Shape,
    s: Value,
    ctx: Value,
    ptr: Type,
    /// Values computed or loaded in this function, by slot.
    cache: HashMap<u32, Val>,
    /// Slots whose results stay in registers only (`liveness::temporaries`).
    elide: &'a HashSet<u32>,
    /// Slots this function writes (itself or through helpers).
    written: HashSet<u32>,
    /// The comparison each boolean computed here came from.
    masks: HashMap<u32, Mask>,
    sigs: HashMap<&'static str, SigRef>,
}

impl<'a, 'b> Emitter<'a, 'b> {
    pub(super) fn new(
        b: &'a mut FunctionBuilder<'b>,
        shape: Shape,
        s: Value,
        ctx: Value,
        ptr: Type,
        elide: &'a HashSet<u32>,
        written: HashSet<u32>,
    ) -> Self {
        Emitter { b, shape, s, ctx, ptr, cache: HashMap::new(), elide, written, masks: HashMap::new(), sigs: HashMap::new() }
    }

    pub(super) fn shape_of(&self) -> Shape {
        self.shape
    }
    pub(super) fn ty(&self) -> Type {
        match self.shape {
            Shape::Scalar => types::F64,
            Shape::Lanes => types::F64X2,
        }
    }
    pub(super) fn parts(&self) -> usize {
        match self.shape {
            Shape::Scalar => 1,
            Shape::Lanes => crate::vm::LANES / 2,
        }
    }
    pub(super) fn flags(&self) -> MemFlags {
        match self.shape {
            Shape::Scalar => MemFlags::trusted(),
            // A `Lane` is only 8-byte aligned.
            Shape::Lanes => MemFlags::new().with_notrap(),
        }
    }
    /// The address of part `k` of slot `i`, as (base, offset).
    fn addr(&mut self, i: u32, k: usize) -> (Value, i32) {
        let bytes = match self.shape {
            Shape::Scalar => 8 * i as i64,
            Shape::Lanes => 64 * i as i64 + 16 * k as i64,
        };
        match i32::try_from(bytes) {
            Ok(off) => (self.s, off),
            Err(_) => (self.b.ins().iadd_imm(self.s, bytes), 0),
        }
    }

    pub(super) fn get(&mut self, i: u32) -> Val {
        if let Some(v) = self.cache.get(&i) {
            return v.clone();
        }
        // A slot this function has not computed is loaded at each use, not kept: with
        // sixteen vector registers, holding every input from its first use to its last
        // spills it to the stack, a store and a load where a reload is one load. A slot it
        // never writes is read-only here, so its loads may move next to their uses.
        let (ty, mut flags) = (self.ty(), self.flags());
        if !self.written.contains(&i) {
            flags = flags.with_readonly().with_can_move();
        }
        (0..self.parts())
            .map(|k| {
                let (base, off) = self.addr(i, k);
                self.b.ins().load(ty, flags, base, off)
            })
            .collect()
    }
    pub(super) fn set(&mut self, i: u32, v: Val) {
        let flags = self.flags();
        let stored = if self.elide.contains(&i) { &[][..] } else { &v[..] };
        for (k, &x) in stored.iter().enumerate() {
            let (base, off) = self.addr(i, k);
            self.b.ins().store(flags, x, base, off);
        }
        self.cache.insert(i, v);
        self.masks.remove(&i);
    }
    /// At the head of a loop: nothing computed before is at hand, but the values `seeds`
    /// (the loop's parameters) are.
    pub(super) fn reset(&mut self, seeds: impl IntoIterator<Item = (u32, Val)>) {
        self.cache.clear();
        self.masks.clear();
        self.cache.extend(seeds);
    }
    /// A slot written behind the compiled code's back (by a helper): reload it.
    fn forget(&mut self, i: u32) {
        self.cache.remove(&i);
        self.masks.remove(&i);
    }
    /// Stores a boolean and remembers the comparison it came from, so a select on it
    /// selects on the comparison instead of comparing the 1.0 / 0.0 again.
    fn set_bool(&mut self, i: u32, m: Mask) {
        let v = self.boolean(&m);
        self.set(i, v);
        self.masks.insert(i, m);
    }

    pub(super) fn constant(&mut self, x: f64) -> Val {
        let c = self.b.ins().f64const(x);
        match self.shape {
            Shape::Scalar => vec![c],
            Shape::Lanes => {
                let v = self.b.ins().splat(types::F64X2, c);
                vec![v; self.parts()]
            }
        }
    }
    pub(super) fn map1(&mut self, x: &Val, f: impl Fn(&mut FunctionBuilder<'b>, Value) -> Value) -> Val {
        x.iter().map(|&a| f(self.b, a)).collect()
    }
    pub(super) fn map2(&mut self, x: &Val, y: &Val, f: impl Fn(&mut FunctionBuilder<'b>, Value, Value) -> Value) -> Val {
        x.iter().zip(y).map(|(&a, &c)| f(self.b, a, c)).collect()
    }
    pub(super) fn cmp(&mut self, cc: FloatCC, x: &Val, y: &Val) -> Mask {
        self.map2(x, y, |b, a, c| b.ins().fcmp(cc, a, c))
    }
    fn and(&mut self, m: &Mask, n: &Mask) -> Mask {
        self.map2(m, n, |b, a, c| b.ins().band(a, c))
    }
    pub(super) fn or(&mut self, m: &Mask, n: &Mask) -> Mask {
        self.map2(m, n, |b, a, c| b.ins().bor(a, c))
    }
    /// `if m then t else e`, lane by lane.
    pub(super) fn select(&mut self, m: &Mask, t: &Val, e: &Val) -> Val {
        match self.shape {
            Shape::Scalar => vec![self.b.ins().select(m[0], t[0], e[0])],
            Shape::Lanes => (0..m.len())
                .map(|k| {
                    let mask = self.b.ins().bitcast(types::F64X2, MemFlags::new().with_endianness(Endianness::Little), m[k]);
                    self.b.ins().bitselect(mask, t[k], e[k])
                })
                .collect(),
        }
    }
    /// 1.0 where `m` holds, else +0.0 (the interpreter's booleans).
    fn boolean(&mut self, m: &Mask) -> Val {
        let (one, zero) = (self.constant(1.0), self.constant(0.0));
        self.select(m, &one, &zero)
    }

    fn signature(&mut self, key: &'static str, params: &[Type], ret: Option<Type>) -> SigRef {
        if let Some(&s) = self.sigs.get(key) {
            return s;
        }
        let mut sig = Signature::new(self.b.func.signature.call_conv);
        sig.params.extend(params.iter().map(|&t| AbiParam::new(t)));
        sig.returns.extend(ret.map(AbiParam::new));
        let r = self.b.import_signature(sig);
        self.sigs.insert(key, r);
        r
    }
    /// Calls the helper at `addr` with `args`: its result, if it has one.
    fn call(&mut self, sig: SigRef, addr: usize, args: &[Value]) -> Option<Value> {
        let callee = self.b.ins().iconst(self.ptr, addr as i64);
        let inst = self.b.ins().call_indirect(sig, callee, args);
        self.b.inst_results(inst).first().copied()
    }
    fn u32(&mut self, x: u32) -> Value {
        self.b.ins().iconst(types::I32, i64::from(x))
    }

    /// A unary function the interpreter computes in Rust: called, not inlined.
    fn call_un(&mut self, f: Un, d: u32, a: u32) {
        match self.shape {
            Shape::Scalar => {
                let x = self.get(a)[0];
                let sig = self.signature("f_f", &[types::F64], Some(types::F64));
                let v = self.call(sig, calls::un_scalar(f), &[x]).expect("a result");
                self.set(d, vec![v]);
            }
            Shape::Lanes => {
                let (dv, av) = (self.u32(d), self.u32(a));
                let sig = self.signature("lanes_un", &[self.ptr, types::I32, types::I32], None);
                let s = self.s;
                self.call(sig, calls::un_lanes(f), &[s, dv, av]);
                self.forget(d);
            }
        }
    }
    fn call_bin(&mut self, f: Bin, d: u32, a: u32, c: u32) {
        match self.shape {
            Shape::Scalar => {
                let (x, y) = (self.get(a)[0], self.get(c)[0]);
                let sig = self.signature("ff_f", &[types::F64, types::F64], Some(types::F64));
                let v = self.call(sig, calls::bin_scalar(f), &[x, y]).expect("a result");
                self.set(d, vec![v]);
            }
            Shape::Lanes => {
                let (dv, av, cv) = (self.u32(d), self.u32(a), self.u32(c));
                let sig = self.signature("lanes_bin", &[self.ptr, types::I32, types::I32, types::I32], None);
                let s = self.s;
                self.call(sig, calls::bin_lanes(f), &[s, dv, av, cv]);
                self.forget(d);
            }
        }
    }
    fn atmo(&mut self, d: u32, atm: u16, q: u16, h: u32) {
        let which = (u32::from(atm) << 16) | u32::from(q);
        let (cx, w) = (self.ctx, self.u32(which));
        match self.shape {
            Shape::Scalar => {
                let x = self.get(h)[0];
                let sig = self.signature("atmo", &[self.ptr, types::I32, types::F64], Some(types::F64));
                let v = self.call(sig, calls::atmo_scalar as *const () as usize, &[cx, w, x]).expect("a result");
                self.set(d, vec![v]);
            }
            Shape::Lanes => {
                let (dv, hv, s) = (self.u32(d), self.u32(h), self.s);
                let sig = self.signature("atmo_lanes", &[self.ptr, types::I32, self.ptr, types::I32, types::I32], None);
                self.call(sig, calls::atmo_lanes as *const () as usize, &[cx, w, s, dv, hv]);
                self.forget(d);
            }
        }
    }
    /// A solve or an interpolation: a helper that writes its slots (result, status, info,
    /// and a solve's body): those leave the cache.
    fn rare(&mut self, op: &Op, tables: &Tables) {
        let (i, d, addr) = match (*op, self.shape) {
            (Op::Solve(i, d), Shape::Scalar) => (i, d, calls::solve_scalar as *const () as usize),
            (Op::Solve(i, d), Shape::Lanes) => (i, d, calls::solve_lanes as *const () as usize),
            (Op::Interp(i, d), Shape::Scalar) => (i, d, calls::interp_scalar as *const () as usize),
            (Op::Interp(i, d), Shape::Lanes) => (i, d, calls::interp_lanes as *const () as usize),
            _ => unreachable!("only solves and interpolations are rare"),
        };
        let (cx, iv, s, dv) = (self.ctx, self.u32(i), self.s, self.u32(d));
        let sig = self.signature("rare", &[self.ptr, types::I32, self.ptr, types::I32], None);
        self.call(sig, addr, &[cx, iv, s, dv]);
        for w in liveness::clobbers(op, tables) {
            self.forget(w);
        }
    }

    /// `slot != 0` lane by lane: the comparison that made the boolean when this function
    /// made it (1.0 where it held, 0.0 elsewhere, so the two agree), else a comparison.
    fn truth(&mut self, c: u32) -> Mask {
        if let Some(m) = self.masks.get(&c) {
            return m.clone();
        }
        let (cv, z) = (self.get(c), self.constant(0.0));
        self.cmp(FloatCC::NotEqual, &cv, &z)
    }

    fn compare(f: Bin) -> FloatCC {
        match f {
            Bin::Lt => FloatCC::LessThan,
            Bin::Le => FloatCC::LessThanOrEqual,
            Bin::Gt => FloatCC::GreaterThan,
            Bin::Ge => FloatCC::GreaterThanOrEqual,
            Bin::Eq => FloatCC::Equal,
            // `x != y` is true when either is NaN, as FloatCC::NotEqual is.
            _ => FloatCC::NotEqual,
        }
    }

    fn bin(&mut self, f: Bin, d: u32, a: u32, c: u32) {
        if !bin_inline(f) {
            return self.call_bin(f, d, a, c);
        }
        let (x, y) = (self.get(a), self.get(c));
        let v = match f {
            Bin::Add => self.map2(&x, &y, |b, p, q| b.ins().fadd(p, q)),
            Bin::Sub => self.map2(&x, &y, |b, p, q| b.ins().fsub(p, q)),
            Bin::Mul => self.map2(&x, &y, |b, p, q| b.ins().fmul(p, q)),
            Bin::Div => self.map2(&x, &y, |b, p, q| b.ins().fdiv(p, q)),
            // NaN if either is, else the smaller (the first when equal): `vm::bin`.
            Bin::Min | Bin::Max => {
                let cc = if f == Bin::Min { FloatCC::LessThan } else { FloatCC::GreaterThan };
                let pick = self.cmp(cc, &y, &x);
                let r = self.select(&pick, &y, &x);
                let nan = self.cmp(FloatCC::Unordered, &x, &y);
                let n = self.constant(f64::NAN);
                self.select(&nan, &n, &r)
            }
            Bin::Lt | Bin::Le | Bin::Gt | Bin::Ge | Bin::Eq | Bin::Ne => {
                let m = self.cmp(Self::compare(f), &x, &y);
                return self.set_bool(d, m);
            }
            Bin::And | Bin::Or => {
                let (mx, my) = (self.truth(a), self.truth(c));
                let m = if f == Bin::And { self.and(&mx, &my) } else { self.or(&mx, &my) };
                return self.set_bool(d, m);
            }
            _ => unreachable!("calls are handled first"),
        };
        self.set(d, v);
    }

    fn un(&mut self, f: Un, d: u32, a: u32) {
        if !un_inline(f) {
            return self.call_un(f, d, a);
        }
        let v = match f {
            Un::Neg => {
                let x = self.get(a);
                self.map1(&x, |b, p| b.ins().fneg(p))
            }
            Un::Abs => {
                let x = self.get(a);
                self.map1(&x, |b, p| b.ins().fabs(p))
            }
            Un::Sqrt => {
                let x = self.get(a);
                self.map1(&x, |b, p| b.ins().sqrt(p))
            }
            Un::Not => {
                let (x, z) = (self.get(a), self.constant(0.0));
                let m = self.cmp(FloatCC::Equal, &x, &z);
                return self.set_bool(d, m);
            }
            Un::IsNan => {
                let x = self.get(a);
                let m = self.cmp(FloatCC::Unordered, &x, &x);
                return self.set_bool(d, m);
            }
            _ => unreachable!("calls are handled first"),
        };
        self.set(d, v);
    }

    /// The ops not `dead`, in order; `prev` is the slot written before the first.
    pub(super) fn ops(&mut self, ops: &[Op], dead: &[bool], mut prev: Option<u32>, tables: &Tables) {
        for (op, &dead) in ops.iter().zip(dead) {
            if !dead {
                self.op(op, prev, tables);
            }
            prev = Some(op.dst());
        }
    }

    /// One op; `prev` is the slot the op before it wrote (the register forms read it).
    fn op(&mut self, op: &Op, prev: Option<u32>, tables: &Tables) {
        let r = || prev.expect("a register form is never the first op (Code::with_tables)");
        match *op {
            Op::Add(d, a, c) => self.bin(Bin::Add, d, a, c),
            Op::Sub(d, a, c) => self.bin(Bin::Sub, d, a, c),
            Op::Mul(d, a, c) => self.bin(Bin::Mul, d, a, c),
            Op::Div(d, a, c) => self.bin(Bin::Div, d, a, c),
            Op::Bin(f, d, a, c) => self.bin(f, d, a, c),
            Op::Un(f, d, a) => self.un(f, d, a),
            Op::Select(d, c, t, e) => {
                let m = self.truth(c);
                let (tv, ev) = (self.get(t), self.get(e));
                let v = self.select(&m, &tv, &ev);
                self.set(d, v);
            }
            Op::CmpSelect(f, d, x, y, t, e) => {
                let (xv, yv, tv, ev) = (self.get(x), self.get(y), self.get(t), self.get(e));
                let m = self.cmp(Self::compare(f), &xv, &yv);
                let v = self.select(&m, &tv, &ev);
                self.set(d, v);
            }
            Op::CmpSelectR(f, d, y, o, r_then) => {
                let (rv, yv, ov) = (self.get(r()), self.get(y), self.get(o));
                let m = self.cmp(Self::compare(f), &rv, &yv);
                let v = if r_then { self.select(&m, &rv, &ov) } else { self.select(&m, &ov, &rv) };
                self.set(d, v);
            }
            Op::Atmo(d, atm, q, h) => self.atmo(d, atm, q, h),
            Op::AddR(d, c) => self.bin(Bin::Add, d, r(), c),
            Op::MulR(d, c) => self.bin(Bin::Mul, d, r(), c),
            Op::SubRC(d, c) => self.bin(Bin::Sub, d, r(), c),
            Op::SubCR(d, c) => self.bin(Bin::Sub, d, c, r()),
            Op::DivRC(d, c) => self.bin(Bin::Div, d, r(), c),
            Op::DivCR(d, c) => self.bin(Bin::Div, d, c, r()),
            Op::SquareR(d) => self.bin(Bin::Mul, d, r(), r()),
            Op::SqrtR(d) => self.un(Un::Sqrt, d, r()),
            Op::MulR2(d1, c1, d2, c2) => {
                self.bin(Bin::Mul, d1, r(), c1);
                self.bin(Bin::Mul, d2, d1, c2);
            }
            Op::Solve(..) | Op::Interp(..) => self.rare(op, tables),
        }
    }
}
