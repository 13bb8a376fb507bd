//! Text to syntax tree: the limits checked before parsing, the pest parser, and its errors
//! turned into diagnostics; `lower` turns the pairs into the tree.

use std::ops::ControlFlow;

use pest::iterators::Pairs;
use pest::Parser as _;

use super::ast::*;
use super::lower::Lower;
use crate::diag::{shorten, Diagnostic, FileId, Span};

#[derive(pest_derive::Parser)]
#[grammar = "../grammar/rdaa.pest"]
struct RdaaParser;

/// Deepest bracket nesting accepted. Real models need a handful; the limit keeps pest's
/// recursive descent far from the end of the stack.
pub const MAX_NESTING: usize = 64;
/// Deepest expression tree accepted after lowering (operators chain without brackets).
pub const MAX_EXPR_DEPTH: usize = 200;
/// Largest source accepted, in bytes.
pub const MAX_SOURCE_BYTES: usize = 8 << 20;

/// pest's effort limit (E0005) grows with the input: a fixed budget rejected valid files
/// for their size alone (a 5 MB comment, a mission of 29,000 legs). What stays bounded is
/// the effort per token and per byte, which only backtracking can exceed. A file of 8 MiB
/// of one-byte tokens gets about 1.8e9 calls.
const BASE_CALLS: usize = 20_000_000;
/// Calls allowed per token; a leg with a label and three expressions costs about 50.
const CALLS_PER_TOKEN: usize = 200;
/// Calls allowed per byte, for whitespace and comments (a comment costs about 3 per byte).
const CALLS_PER_BYTE: usize = 8;

fn call_budget(bytes: usize, tokens: usize) -> usize {
    BASE_CALLS + CALLS_PER_TOKEN * tokens + CALLS_PER_BYTE * bytes
}

/// pest's call limit and error detail are process-wide settings read when a parse starts:
/// parses on other threads (tests, tools) must not see each other's settings.
static PEST_SETTINGS: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Runs pest with the budget for `tokens`; a failure becomes one diagnostic.
fn run_pest<'t>(file: FileId, rule: Rule, text: &'t str, tokens: usize) -> Result<Pairs<'t, Rule>, Vec<Diagnostic>> {
    let _settings = PEST_SETTINGS.lock().unwrap_or_else(|e| e.into_inner());
    pest::set_call_limit(std::num::NonZeroUsize::new(call_budget(text.len(), tokens)));
    let e = match RdaaParser::parse(rule, text) {
        Ok(pairs) => return Ok(pairs),
        Err(e) => e,
    };
    if let pest::error::ErrorVariant::CustomError { message } = &e.variant {
        if message.contains("limit reached") {
            let at = match e.location {
                pest::error::InputLocation::Pos(p) => p,
                pest::error::InputLocation::Span((s, _)) => s,
            };
            let hint = format!(
                "the parser's effort is bounded by the size of the file ({} calls for this one), \
                 which only deeply backtracking input exceeds; simplify the nesting around here",
                call_budget(text.len(), tokens)
            );
            return Err(vec![Diagnostic::error("E0005", "the parser gave up on this input (too complex)")
                .at(Span::new(file, at, at))
                .label("gave up here")
                .hint(hint)]);
        }
    }
    // pest's error detail costs time on every parse, so it is collected only to explain a
    // failure: it knows the furthest position reached and the literal tokens expected there.
    pest::set_error_detail(true);
    let detail = RdaaParser::parse(rule, text).err().and_then(|e| e.parse_attempts()).map(|a| Furthest {
        pos: a.max_position,
        rules: a.call_stacks().iter().filter_map(|c| c.deepest.get_rule().copied()).collect(),
        tokens: a.expected_tokens().iter().map(|t| t.to_string()).collect(),
    });
    pest::set_error_detail(false);
    Err(vec![pest_error(file, text, e, detail.as_ref())])
}

/// What pest's error detail says about the furthest position it reached.
struct Furthest {
    pos: usize,
    /// The rules that failed there.
    rules: Vec<Rule>,
    /// The literal tokens expected there (and `BUILTIN_RULE` for classes such as `LETTER`).
    tokens: Vec<String>,
}

/// Parses one source text. Runs on a thread with a large stack so that pathological input
/// (100,000 nested brackets or chained `^`) is rejected with a diagnostic, never a crash.
pub fn parse_file(file: FileId, text: &str) -> Result<File, Vec<Diagnostic>> {
    let tokens = prescan(file, text)?;
    let owned = text.to_string();
    let handle =
        std::thread::Builder::new().name("rdaa-parse".into()).stack_size(256 << 20).spawn(move || parse_inner(file, &owned, tokens));
    match handle {
        Ok(h) => h.join().unwrap_or_else(|_| Err(vec![Diagnostic::error("E0001", "internal error: the parser stopped unexpectedly")])),
        Err(_) => parse_inner(file, text, tokens),
    }
}

/// Cheap checks before pest runs: size, NUL bytes (binary files), bracket depth. Returns
/// the number of tokens outside comments (roughly: words, numbers, strings, punctuation),
/// which sets pest's effort budget.
fn prescan(file: FileId, text: &str) -> Result<usize, Vec<Diagnostic>> {
    match first_problem(file, text) {
        ControlFlow::Continue(tokens) => Ok(tokens),
        ControlFlow::Break(d) => Err(vec![d]),
    }
}

/// The scan itself: it breaks off at the first problem, or goes on to count the tokens.
fn first_problem(file: FileId, text: &str) -> ControlFlow<Diagnostic, usize> {
    if text.len() > MAX_SOURCE_BYTES {
        return ControlFlow::Break(
            Diagnostic::error("E0002", format!("file is too large ({} bytes; the limit is {} bytes)", text.len(), MAX_SOURCE_BYTES))
                .hint("rdaa files are small text files; is this the right file?"),
        );
    }
    if let Some(pos) = text.find('\0') {
        return ControlFlow::Break(
            Diagnostic::error("E0003", "this looks like a binary file, not rdaa source")
                .at(Span::new(file, pos, pos + 1))
                .label("NUL byte")
                .hint("pass a .rdaa text file"),
        );
    }
    let mut depth = 0usize;
    let bytes = text.as_bytes();
    let mut i = 0;
    let mut tokens = 0usize;
    let mut in_word = false;
    while i < bytes.len() {
        let b = bytes[i];
        let word_byte = b.is_ascii_alphanumeric() || b == b'_' || b == b'.' || b >= 0x80;
        if !word_byte || b == b'"' {
            in_word = false;
        }
        match b {
            b'"' => {
                tokens += 1;
                // Strings end on the same line; an open one is the user's real problem, and
                // naming it beats pest's "expected a string".
                let close = bytes[i + 1..].iter().position(|&c| c == b'"' || c == b'\n');
                match close {
                    Some(k) if bytes[i + 1 + k] == b'"' => i += k + 1,
                    _ => {
                        return ControlFlow::Break(
                            Diagnostic::error("E0103", "unterminated string")
                                .at(Span::new(file, i, i + 1))
                                .label("this string is not closed on its line")
                                .hint("add the closing `\"`; strings cannot span lines"),
                        )
                    }
                }
            }
            b'/' if bytes.get(i + 1) == Some(&b'/') => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
            }
            b'#' => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
            }
            b'/' if bytes.get(i + 1) == Some(&b'*') => match text[i + 2..].find("*/") {
                Some(k) => i += k + 3,
                None => {
                    return ControlFlow::Break(
                        Diagnostic::error("E0104", "unterminated block comment")
                            .at(Span::new(file, i, i + 2))
                            .label("this comment is never closed")
                            .hint("close it with `*/`"),
                    )
                }
            },
            b'(' | b'[' | b'{' => {
                tokens += 1;
                depth += 1;
                if depth > MAX_NESTING {
                    return ControlFlow::Break(
                        Diagnostic::error("E0004", format!("brackets nested more than {MAX_NESTING} deep"))
                            .at(Span::new(file, i, i + 1))
                            .label("too deep here")
                            .hint("split the expression with `let` definitions"),
                    );
                }
            }
            b')' | b']' | b'}' => {
                tokens += 1;
                depth = depth.saturating_sub(1);
            }
            _ if b.is_ascii_whitespace() => {}
            _ if word_byte => {
                if !in_word {
                    tokens += 1;
                    in_word = true;
                }
            }
            _ => tokens += 1,
        }
        i += 1;
    }
    ControlFlow::Continue(tokens)
}

fn parse_inner(file: FileId, text: &str, tokens: usize) -> Result<File, Vec<Diagnostic>> {
    let mut pairs = run_pest(file, Rule::file, text, tokens)?;
    let mut lw = Lower::new(file);
    let top = pairs.next().expect("the file rule always yields one pair");
    let mut items = Vec::new();
    for p in top.into_inner() {
        if p.as_rule() == Rule::EOI {
            break;
        }
        if let Some(item) = lw.item(p) {
            items.push(item);
        }
    }
    if lw.errors.is_empty() {
        Ok(File { items })
    } else {
        Err(lw.errors)
    }
}

/// Parses a single expression (tests, and `rdaa eval`-style tools).
pub fn parse_expr(file: FileId, text: &str) -> Result<Expr, Vec<Diagnostic>> {
    let tokens = prescan(file, text)?;
    let mut pairs = run_pest(file, Rule::expr_only, text, tokens)?;
    let mut lw = Lower::new(file);
    let p = pairs.next().unwrap().into_inner().next().unwrap();
    let e = lw.expr(p);
    if lw.errors.is_empty() {
        Ok(e)
    } else {
        Err(lw.errors)
    }
}

/// Parses a unit expression alone (CSV headers).
pub fn parse_unit(file: FileId, text: &str) -> Result<UnitExpr, Vec<Diagnostic>> {
    let mut pairs = run_pest(file, Rule::unit_only, text, text.len())?;
    let mut lw = Lower::new(file);
    let p = pairs.next().unwrap().into_inner().next().unwrap();
    let u = lw.unit_expr(p);
    if lw.errors.is_empty() {
        Ok(u)
    } else {
        Err(lw.errors)
    }
}

/// What a rule is called in messages ("expected a unit", not "expected unit_power").
fn rule_name(r: &Rule) -> Option<&'static str> {
    use Rule::*;
    Some(match r {
        EOI => "end of file",
        item | use_item | import_item | model_item | geometry_item | mission_item | atmosphere_item | pipeline_item | study_item => {
            "an item (`use`, `import`, `fn`, `model`, `geometry`, `mission`, `atmosphere`, `pipeline` or `study`)"
        }
        function_item | fn_kw => "`fn`",
        fn_param => "a parameter `name: unit`",
        use_kw => "`use`",
        import_kw => "`import`",
        model_kw => "`model`",
        geometry_kw => "`geometry`",
        mission_kw => "`mission`",
        atmosphere_kw => "`atmosphere`",
        pipeline_kw => "`pipeline`",
        study_kw => "`study`",
        input_decl | in_kw => "`in`",
        output_decl | out_kw => "`out`",
        let_decl | let_kw => "`let`",
        output_assign => "an assignment `name = expression`",
        param_def => "a parameter `name = expression`",
        extends_clause | extends_kw => "`extends`",
        start_point | start_kw => "`start (x, y, z)`",
        leg | move_leg | hover_leg | leg_kind | climb_kw | descend_kw | cruise_kw | hover_kw => {
            "a leg (`climb`, `cruise`, `descend` or `hover`)"
        }
        to_kw => "`to`",
        for_kw | for_clause => "`for`",
        in_clause => "`in`",
        altitude => "an altitude",
        at_clause | at_kw => "`at <speed>`",
        until_clause | until_kw => "`until <condition>`",
        within_clause | within_kw => "`within <time>`",
        wind_clause | wind_kw => "`wind <speed> from <direction>`",
        from_kw => "`from <direction>`",
        length_clause | length_kw => "`length`",
        point => "a point `(x, y, z)`",
        table_source => "`table \"file.csv\"`",
        table_item | table_kw => "`table`",
        isa_source | isa1976_kw => "`isa1976`",
        state_decl | state_kw => "`state`",
        stage_decl | stage_kw => "`stage`",
        binding => "an input binding `name = expression`",
        rate_decl | rate_kw => "`rate`",
        output_def | output_kw => "`output`",
        require_def | require_kw => "`require NAME: condition`",
        reduction | last_kw | first_kw | sum_kw | mean_kw | integral_kw | min_kw | max_kw | end_kw => {
            "a reduction (`last`, `first`, `sum`, `mean`, `integral`, `min`, `max`, `end`)"
        }
        integrator_def | integrator_kw => "`integrator euler step <time>`",
        euler_kw => "`euler`",
        step_kw => "`step`",
        run_def | run_kw => "`run <pipeline> on <geometries> over <missions>`",
        on_kw => "`on`",
        over_kw => "`over`",
        with_kw => "`with`",
        geometry_ref => "a geometry name",
        expr | if_expr | binary | unary | power | postfix | call | callee | path | bool_lit | quantity | number => "an expression",
        departure | as_kw => "`as <unit> because \"reason\"`",
        because_kw => "`because \"reason\"`",
        if_kw => "`if`",
        then_kw => "`then`",
        else_kw => "`else`",
        or_op | and_op | le_op | ge_op | eq_op | ne_op | lt_op | gt_op | add_op | sub_op | mul_op | div_op => "an operator",
        neg_op | not_op => "an expression",
        literal_unit | simple_unit_chain | bracket_unit | unit_expr | unit_div | unit_product | unit_power | unit_atom | unit_expr_ws
        | unit_one | unit_symbol => "a unit",
        exponent => "an integer or fraction exponent",
        string | string_body => "a string in double quotes",
        dotted_id => "a dotted module id (`hover.momentum`)",
        ident | ident_raw => "a name",
        keyword => return None,
        _ => return None,
    })
}

/// A character that may continue a name (the grammar's `ident_raw`).
fn is_name_char(c: char) -> bool {
    c.is_alphabetic() || c.is_ascii_digit() || c == '_' || unicode_normalization::char::is_combining_mark(c)
}

/// The word at `pos` as the grammar reads words, or its first character.
fn word_at(text: &str, pos: usize) -> &str {
    let rest = &text[pos..];
    let len: usize = rest.chars().take_while(|&c| is_name_char(c)).map(char::len_utf8).sum();
    match (len, rest.chars().next()) {
        (0, Some(c)) => &rest[..c.len_utf8()],
        _ => &rest[..len],
    }
}

fn describe_found(text: &str, pos: usize) -> String {
    match text[pos..].chars().next() {
        None => "end of file".to_string(),
        Some(c) if c.is_whitespace() => "whitespace".to_string(),
        Some(_) => format!("`{}`", shorten(word_at(text, pos))),
    }
}

/// Whether pest's message would name what it found among what it expected ("expected
/// `state`, found `state`"): a construct that starts here failed further on, and pest
/// reports the start because no rule, only a literal such as `:`, failed there.
fn contradicts(positives: &[Rule], word: &str) -> bool {
    if word.is_empty() || !word.chars().next().is_some_and(|c| c.is_alphabetic() || c == '_') {
        return false;
    }
    let quoted = format!("`{word}`");
    if positives.iter().any(|r| rule_name(r) == Some(quoted.as_str())) {
        return true;
    }
    let takes_name = [Rule::ident, Rule::output_assign, Rule::param_def, Rule::binding, Rule::geometry_ref];
    !is_keyword(word) && positives.iter().any(|r| takes_name.contains(r))
}

/// The syntax error at the furthest position pest reached, from its error detail.
fn furthest_error(file: FileId, text: &str, at: &Furthest, start: usize, keywords: &[&str]) -> Option<Diagnostic> {
    let pos = at.pos;
    if pos <= start || pos > text.len() || !text.is_char_boundary(pos) {
        return None;
    }
    // Layout, and what would continue the name before: a name could always be longer.
    let not_syntax = ["//", "#", "/*", " ", "\t", "\r", "\n", "\u{FEFF}", "BUILTIN_RULE", "_"];
    // A literal that failed is named by itself; pest names the rule around it as the
    // failed rule too (`let` for the `=` of a `let`), so rules count only without literals.
    let mut names: Vec<String> =
        at.tokens.iter().filter(|t| !not_syntax.contains(&t.as_str()) && !t.contains("..")).map(|t| format!("`{t}`")).collect();
    if names.is_empty() {
        names = at.rules.iter().filter_map(|r| rule_name(r).map(str::to_string)).collect();
    }
    names.sort();
    names.dedup();
    if names.len() > 1 {
        names.retain(|n| n != "a name");
    }
    if names.is_empty() {
        return None;
    }
    let found = describe_found(text, pos);
    let end = text[pos..].chars().next().map(|c| pos + c.len_utf8()).unwrap_or(pos);
    let mut d = Diagnostic::error("E0100", format!("syntax error: expected {}, found {found}", one_of(&names)))
        .at(Span::new(file, pos, end))
        .label(format!("unexpected {found}"));
    if let Some(c) = text[pos..].chars().next().filter(|&c| c.is_alphanumeric() && !is_name_char(c)) {
        d = d.hint(format!("`{c}` cannot be part of a name: names are letters, the digits 0-9 and `_`"));
    } else if let Some(h) = keyword_run_on(text, start, keywords) {
        d = d.hint(h);
    }
    Some(d)
}

/// `inx: m` for `in x: m`: the word at `start` begins with a keyword expected there.
fn keyword_run_on(text: &str, start: usize, keywords: &[&str]) -> Option<String> {
    let word = word_at(text, start);
    let kw = keywords.iter().find(|k| word.len() > k.len() && word.starts_with(*k))?;
    Some(format!(
        "`{}` is read as one name; a keyword needs a space after it: did you mean `{kw} {}`?",
        shorten(word),
        shorten(&word[kw.len()..])
    ))
}

/// `a`, `a or b`, `a, b or c`.
fn one_of<S: AsRef<str>>(names: &[S]) -> String {
    match names {
        [] => "valid rdaa syntax".to_string(),
        [one] => one.as_ref().to_string(),
        [rest @ .., last] => format!("{} or {}", rest.iter().map(|s| s.as_ref()).collect::<Vec<_>>().join(", "), last.as_ref()),
    }
}

fn pest_error(file: FileId, text: &str, e: pest::error::Error<Rule>, detail: Option<&Furthest>) -> Diagnostic {
    use pest::error::{ErrorVariant, InputLocation};
    let (start, end) = match e.location {
        InputLocation::Pos(p) => (p, p),
        InputLocation::Span((s, e)) => (s, e),
    };
    if let ErrorVariant::ParsingError { positives, .. } = &e.variant {
        if contradicts(positives, word_at(text, start)) {
            let keywords: Vec<&str> = positives
                .iter()
                .filter_map(rule_name)
                .filter_map(|n| n.strip_prefix('`')?.strip_suffix('`'))
                .filter(|k| is_keyword(k))
                .collect();
            if let Some(d) = detail.and_then(|a| furthest_error(file, text, a, start, &keywords)) {
                return d;
            }
        }
    }
    // Point at the offending character (or the end of input).
    let end = if end > start { end } else { text[start..].chars().next().map(|c| start + c.len_utf8()).unwrap_or(start) };
    let found = describe_found(text, start);
    let (message, hint) = match &e.variant {
        ErrorVariant::ParsingError { positives, .. } => {
            let mut names: Vec<&str> = positives.iter().filter_map(rule_name).collect();
            names.sort();
            names.dedup();
            let expected = one_of(&names);
            let word = word_at(text, start);
            let item_kw = ["model", "geometry", "mission", "atmosphere", "pipeline", "study", "sweep", "use", "import", "fn"];
            let hint = if item_kw.contains(&word) && e.line_col != pest::error::LineColLocation::Pos((1, 1)) {
                Some(format!("a new `{word}` starts here: is a closing `}}` or `)` missing before it?"))
            } else if positives.contains(&Rule::ident) && found.starts_with('`') && is_keyword(word) {
                Some(format!("{found} is a keyword and cannot be used as a name"))
            } else if found == "end of file" {
                Some("the file ends too early: is a closing `}` or `)` missing?".to_string())
            } else {
                text[start..]
                    .chars()
                    .next()
                    .filter(|&c| c.is_alphanumeric() && !is_name_char(c))
                    .map(|c| format!("`{c}` cannot be part of a name: names are letters, the digits 0-9 and `_`"))
            };
            (format!("syntax error: expected {expected}, found {found}"), hint)
        }
        ErrorVariant::CustomError { message } => (message.clone(), None),
    };
    let mut d = Diagnostic::error("E0100", message).at(Span::new(file, start, end)).label(format!("unexpected {found}"));
    if let Some(h) = hint {
        d = d.hint(h);
    }
    d
}

fn is_keyword(w: &str) -> bool {
    RdaaParser::parse(Rule::keyword, w).map(|p| p.as_str() == w).unwrap_or(false)
}
