//! A model module compiled as a plain function of some of its inputs (plots, tables of a
//! relation): the other inputs take their defaults.

use std::collections::HashMap;

use crate::atmosphere::Atmosphere;
use crate::check::expr::{Builder, Operand, Ty, Val, Var};
use crate::check::model;
use crate::diag::Diagnostic;
use crate::syntax::ast::{self, ModelMember};
use crate::vm::{Code, Lane, LANES};

/// A model module compiled as a plain function of some of its inputs (plots, tables of a
/// relation): the other inputs take their defaults.
pub struct ModelFn {
    init: Vec<f64>,
    code: Code,
    inputs: Vec<u32>,
    /// (output name, slot), in declaration order.
    pub outputs: Vec<(String, u32)>,
    /// (requirement name, slot: 1 while it holds), in declaration order, a nested model's
    /// named by its stage (`rotor.tip_mach`).
    pub requirements: Vec<(String, u32)>,
    atmospheres: Vec<Atmosphere>,
    /// The solves and interpolations that can fail at run time, with their status slots.
    fault_sites: Vec<crate::check::fault::FaultSite>,
}

impl ModelFn {
    /// Compiles `model` with `inputs` (in SI, in this order) as the arguments.
    pub fn new(model: &ast::Model, inputs: &[&str]) -> Result<ModelFn, Vec<Diagnostic>> {
        ModelFn::with_builder(Builder::default(), model, inputs)
    }

    /// As [`ModelFn::new`], with a builder that knows the world's functions and atmospheres
    /// (`check::Context::builder`), for modules that call them.
    pub fn with_builder(b: Builder, model: &ast::Model, inputs: &[&str]) -> Result<ModelFn, Vec<Diagnostic>> {
        ModelFn::with_tables(b, model, inputs, &[])
    }

    /// As [`ModelFn::with_builder`], with table inputs bound to tables read by the caller.
    pub fn with_tables(
        b: Builder,
        model: &ast::Model,
        inputs: &[&str],
        tables: &[(&str, crate::loader::BoundTable)],
    ) -> Result<ModelFn, Vec<Diagnostic>> {
        let args: Vec<(&str, Option<u32>)> = inputs.iter().map(|n| (*n, None)).collect();
        ModelFn::with_arrays(b, model, &args, tables)
    }

    /// As [`ModelFn::with_tables`], where an argument `(name, Some(n))` is an array input
    /// given as `n` numbers: `n` consecutive arguments, its elements in order.
    pub fn with_arrays(
        mut b: Builder,
        model: &ast::Model,
        inputs: &[(&str, Option<u32>)],
        tables: &[(&str, crate::loader::BoundTable)],
    ) -> Result<ModelFn, Vec<Diagnostic>> {
        let mut binds = Vec::new();
        for (want, t) in tables {
            let decl = model.members.iter().find_map(|m| match m {
                ModelMember::TableInput(ti) if ti.name.name == *want => Some(&ti.name),
                _ => None,
            });
            let Some(name) = decl else {
                return Err(vec![
                    Diagnostic::error("E0420", format!("model `{}` has no table input `{want}`", model.id.name)).at(model.id.span)
                ]);
            };
            let v = match t {
                crate::loader::BoundTable::One(t) => b.table_value(std::sync::Arc::clone(t)),
                crate::loader::BoundTable::Family(f) => b.family_value(std::sync::Arc::clone(f)),
            };
            binds.push((name.clone(), v));
        }
        let mut slots = Vec::new();
        for &(want, len) in inputs {
            let decl = model.members.iter().find_map(|m| match m {
                ModelMember::Input { name, unit, .. } if name.name == *want => Some((name, unit)),
                _ => None,
            });
            let Some((name, unit)) = decl else {
                return Err(vec![Diagnostic::error("E0420", format!("model `{}` has no input `{want}`", model.id.name)).at(model.id.span)]);
            };
            let Some(u) = b.unit(unit) else { return Err(b.diags) };
            let one = |b: &mut Builder, slots: &mut Vec<u32>, slot_name: &str| {
                let s = b.input_slot(slot_name, Var::Design);
                slots.push(s);
                Val { ty: Ty::Num(u.dim), var: Var::Design, op: Operand::Slot(s) }
            };
            let v = match len {
                None => one(&mut b, &mut slots, want),
                Some(n) => {
                    let items: Vec<Val> = (0..n).map(|i| one(&mut b, &mut slots, &format!("{want}[{i}]"))).collect();
                    let Some(v) = b.array_of(items, name.span) else { return Err(b.diags) };
                    v
                }
            };
            binds.push((name.clone(), v));
        }
        let outs = model::inline(&mut b, model, &binds, model.id.span, &HashMap::new());
        // A warning (a requirement false at every point) is the verdict's to tell.
        b.diags.retain(|d| d.severity == crate::diag::Severity::Error);
        let Some(outs) = outs.filter(|_| b.diags.is_empty()) else { return Err(b.diags) };
        let requirements = std::mem::take(&mut b.model_requires).into_iter().map(|r| (r.name, r.slot)).collect();
        let mut outputs = Vec::new();
        for m in &model.members {
            if let ModelMember::Output { name, .. } = m {
                let v = outs[&name.name];
                if v.ty.array_len().is_some() {
                    // An array output is one output per element, `phi[0]`, `phi[1]`, ...
                    for (i, e) in b.elements(&v).into_iter().enumerate() {
                        let s = b.slot(e);
                        outputs.push((format!("{}[{i}]", name.name), s));
                    }
                } else {
                    outputs.push((name.name.clone(), b.slot(v)));
                }
            }
        }
        // `slot` of an array output reports E0361 and gives a NaN slot: never a silent NaN.
        if !b.diags.is_empty() {
            return Err(b.diags);
        }
        let [design, leg, step] = std::mem::take(&mut b.code);
        debug_assert!(leg.is_empty() && step.is_empty());
        // What a caller reads of the slots: outputs, verdicts, and the faults' status and
        // numbers (`fault`); compiled code need not compute or store anything else.
        let fault_sites = std::mem::take(&mut b.fault_sites);
        let read: std::collections::HashSet<u32> = outputs
            .iter()
            .chain(&requirements)
            .map(|(_, s)| *s)
            .chain(fault_sites.iter().flat_map(|f| std::iter::once(f.status()).chain(f.info())))
            .collect();
        Ok(ModelFn {
            init: b.init.clone(),
            code: Code::with_tables(design, b.code_tables()).keeping(read),
            inputs: slots,
            outputs,
            requirements,
            fault_sites,
            atmospheres: b.atmospheres,
        })
    }

    /// Why the evaluation at `x` failed, if a solve or an interpolation did (the first in
    /// code order): its located diagnostic, `when` saying where ("at row 3").
    pub fn fault(&self, x: &[f64], when: &str) -> Option<Diagnostic> {
        let mut slots = Vec::new();
        self.eval(x, &mut slots);
        self.fault_sites.iter().find_map(|site| {
            let code = slots[site.status() as usize];
            if code == 0.0 {
                return None;
            }
            let [a, b] = site.info();
            site.diagnostic(code, [slots[a as usize], slots[b as usize]], when)
        })
    }

    /// The outputs (SI, declaration order) at the given input values (SI), then each
    /// requirement's verdict (1 while it holds, else 0), in declaration order: one run gives
    /// both, so a caller that reads only the outputs zips them with `outputs`.
    pub fn eval(&self, x: &[f64], scratch: &mut Vec<f64>) -> Vec<f64> {
        scratch.clear();
        scratch.extend_from_slice(&self.init);
        for (s, v) in self.inputs.iter().zip(x) {
            scratch[*s as usize] = *v;
        }
        self.code.run(scratch, &self.atmospheres);
        self.outputs.iter().chain(&self.requirements).map(|(_, s)| scratch[*s as usize]).collect()
    }

    pub fn output(&self, name: &str) -> Option<usize> {
        self.outputs.iter().position(|(n, _)| n == name)
    }

    /// The outputs (SI, declaration order) and verdicts for [`LANES`] input points at once: `x[i]` holds
    /// input `i` of every lane. Each lane gets exactly the bits [`ModelFn::eval`] gives it
    /// (the same ops in the same order, `vm::Code::run_lanes`).
    pub fn eval_lanes(&self, x: &[Lane], scratch: &mut Vec<Lane>) -> Vec<Lane> {
        scratch.clear();
        scratch.extend(self.init.iter().map(|&v| [v; LANES]));
        for (s, v) in self.inputs.iter().zip(x) {
            scratch[*s as usize] = *v;
        }
        self.code.run_lanes(scratch, &self.atmospheres);
        self.outputs.iter().chain(&self.requirements).map(|(_, s)| scratch[*s as usize]).collect()
    }
}
