//! rdaa: a units-checked study language and engine for the preliminary design of small
//! rotorcraft UAVs. See ARCHITECTURE.md for the phases and the data flow.

// `!(x <= limit)` is how a check says "fails, and NaN fails too"; `x > limit` would let NaN
// through.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// A `Diagnostic` is returned on cold paths only (bad input); boxing it would buy nothing.
#![allow(clippy::result_large_err)]

pub mod atmosphere;
pub mod check;
pub mod cli;
pub mod diag;
pub mod diag_json;
pub mod error;
pub mod eval;
pub mod exec;
pub mod figures;
pub mod finite;
pub mod loader;
pub mod lsp;
#[cfg(feature = "native")]
pub mod native;
pub mod numfmt;
pub mod output;
pub mod plot;
pub mod solver;
pub mod steps;
pub mod sweep;
pub mod syntax;
pub mod table;
pub mod thesis;
pub mod unended;
pub mod unit_expr;
pub mod units;
pub mod validate;
pub mod vm;
