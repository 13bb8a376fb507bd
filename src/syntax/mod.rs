//! Front end: source text to syntax tree.

pub mod ast;
pub mod lower;
mod parse;

use std::borrow::Cow;

pub use parse::{parse_expr, parse_file, parse_unit, MAX_EXPR_DEPTH, MAX_NESTING};

/// A name in Unicode NFC: `é` typed as one code point and as `e` plus a combining accent
/// are one name. Names already in NFC (all ASCII names) are returned as they are.
pub fn nfc(s: &str) -> Cow<'_, str> {
    use unicode_normalization::{is_nfc_quick, IsNormalized, UnicodeNormalization};
    match is_nfc_quick(s.chars()) {
        IsNormalized::Yes => Cow::Borrowed(s),
        _ => Cow::Owned(s.nfc().collect()),
    }
}
