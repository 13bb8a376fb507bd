//! Which results compiled code need not store: a slot that only ops of the same compiled
//! function read, from the register that holds it, is a temporary. The interpreter stores
//! every result; skipping the stores changes no value, only what the slot vector holds
//! afterwards, so it is done only for code whose readers outside are known
//! ([`crate::vm::Code::keeping`]).

use std::collections::{HashMap, HashSet};

use super::{emit, Shape, CHUNK};
use crate::vm::{self, Op, Tables};

/// The ops that read their operands from memory rather than from registers: solves and
/// interpolations (their helpers read the slots), and in lanes every operation that is a
/// call (the helper reads the operand lanes from their slots).
fn reads_memory(op: &Op, shape: Shape) -> bool {
    match *op {
        Op::Solve(..) | Op::Interp(..) => true,
        _ if shape == Shape::Scalar => false,
        Op::Atmo(..) => true,
        Op::Un(f, ..) => !emit::un_inline(f),
        Op::Bin(f, ..) => !emit::bin_inline(f),
        _ => false,
    }
}

/// The slots `op` reads, the register (the previous op's slot, `prev`) included.
fn reads(op: &Op, prev: Option<u32>, t: &Tables) -> Vec<u32> {
    let mut r = vm::reads(op, t);
    if vm::reads_register(op) {
        r.extend(prev);
    }
    r
}

/// The slots of `ops` whose stores can be left out, given the slots read outside them.
pub fn temporaries(ops: &[Op], t: &Tables, shape: Shape, outside: &HashSet<u32>) -> HashSet<u32> {
    // Per slot: (index of its one write, number of writes).
    let mut written = HashMap::<u32, (usize, usize)>::new();
    for (i, op) in ops.iter().enumerate() {
        for w in vm::writes(op, t) {
            written.entry(w).and_modify(|e| e.1 += 1).or_insert((i, 1));
        }
    }
    let mut keep = HashSet::<u32>::new();
    let mut prev = None;
    for (i, op) in ops.iter().enumerate() {
        for r in reads(op, prev, t) {
            let Some(&(w, _)) = written.get(&r) else { continue };
            // Read before it is written (the value of the previous run), from memory, or in
            // another function: it must be in its slot.
            if w >= i || reads_memory(op, shape) || w / CHUNK != i / CHUNK {
                keep.insert(r);
            }
        }
        prev = Some(op.dst());
    }
    written
        .into_iter()
        .filter(|&(s, (i, n))| {
            // A rare op writes its own slots in memory; MulR2's first product is read by its
            // second in the same op, from the register.
            n == 1 && !keep.contains(&s) && !outside.contains(&s) && !matches!(ops[i], Op::Solve(..) | Op::Interp(..))
        })
        .map(|(s, _)| s)
        .collect()
}

/// Every slot a solve or an interpolation writes, its body's (and nested bodies') included:
/// what a helper call changes in memory behind the compiled code's back.
pub fn clobbers(op: &Op, t: &Tables) -> Vec<u32> {
    let mut out = vm::writes(op, t);
    if let Op::Solve(i, _) = *op {
        let sv = &t.solves[i as usize];
        out.push(sv.unknown);
        for body_op in sv.body.iter().chain(&sv.lane_body) {
            out.extend(clobbers(body_op, t));
        }
    }
    out
}

/// The ops of `ops` whose results nothing reads, given the slots read outside them: they
/// need not run at all. An `if` whose condition folds still has both arms compiled (the
/// choice is made after the arms), and a BEM rotor's unused windmill branch was 30 of 75
/// ops an inflow iteration. Solves and interpolations always run: their status is the
/// fault a run reports, on either engine.
pub fn dead(ops: &[Op], t: &Tables, outside: &HashSet<u32>) -> Vec<bool> {
    let written: HashSet<u32> = ops.iter().flat_map(|op| vm::writes(op, t)).collect();
    let mut needed = outside.clone();
    loop {
        let (dead, live_in) = backward(ops, t, &needed);
        // A slot read before the list writes it holds the previous run's value (a list runs
        // again, every step): the list's last write of it is needed.
        let more: Vec<u32> = live_in.into_iter().filter(|s| written.contains(s) && !needed.contains(s)).collect();
        if more.is_empty() {
            return dead;
        }
        needed.extend(more);
    }
}

/// Backward liveness from `needed`: which ops are dead, and the slots live on entry.
fn backward(ops: &[Op], t: &Tables, needed: &HashSet<u32>) -> (Vec<bool>, HashSet<u32>) {
    let mut live = needed.clone();
    let mut dead = vec![false; ops.len()];
    for (i, op) in ops.iter().enumerate().rev() {
        let w = vm::writes(op, t);
        if !matches!(op, Op::Solve(..) | Op::Interp(..)) && !w.iter().any(|s| live.contains(s)) {
            dead[i] = true;
            continue;
        }
        for s in &w {
            live.remove(s);
        }
        let prev = i.checked_sub(1).map(|j| ops[j].dst());
        live.extend(reads(op, prev, t));
    }
    (dead, live)
}
