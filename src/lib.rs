//! rdaa: a units-checked study language and engine for the preliminary design of small
//! rotorcraft UAVs. See ARCHITECTURE.md for the phases and the data flow.

pub mod atmosphere;
pub mod check;
pub mod cli;
pub mod diag;
pub mod exec;
pub mod figures;
pub mod finite;
pub mod loader;
pub mod output;
pub mod plot;
pub mod sweep;
pub mod syntax;
pub mod thesis;
pub mod unit_expr;
pub mod units;
pub mod vm;
