//! Front end: source text to syntax tree.

pub mod ast;
mod parse;

pub use parse::{parse_expr, parse_file, parse_unit, MAX_EXPR_DEPTH, MAX_NESTING};
