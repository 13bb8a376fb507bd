//! rdaa: a units-checked study language and engine for the preliminary design of small
//! rotorcraft UAVs. See ARCHITECTURE.md for the phases and the data flow.

pub mod atmosphere;
pub mod cli;
pub mod compile;
pub mod diag;
pub mod error;
pub mod exec;
pub mod figures;
pub mod loader;
pub mod output;
pub mod plan;
pub mod plot;
pub mod study;
pub mod sweep;
pub mod syntax;
pub mod thesis;
pub mod units;
pub mod vm;
